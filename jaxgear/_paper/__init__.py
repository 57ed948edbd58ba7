"""The paper's reproduction: Zhao et al. (2019) Table II under stated error hypotheses."""
