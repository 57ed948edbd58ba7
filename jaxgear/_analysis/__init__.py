"""Analysis: load-sharing coefficients, sensitivities, sweeps, design and calibration, the paper's table."""
