"""The sleeve-thickness range a study covers by default: the paper's, within the stage's rim.

Zhao et al. (2019) study sleeves of t = 3-18 mm (Fig. 7, at 3 mm steps). A sleeve is a
wall of the rim's outer cylinder, so it cannot be thicker than the rim,
$h_r$ = `ring.rim_radius - ring.root_radius`: a stage with a thinner rim studies
3 mm to $h_r$. `sweep`'s callers, `sleeve_study`, `optimise` and the command line take
their default ranges from here.
"""

import numpy as np

from .._core.schema import is_close_to
from .system import PlanetarySystem

#: The paper's sleeve thicknesses (Fig. 7), m.
PAPER_SLEEVE_THICKNESSES = (3e-3, 6e-3, 9e-3, 12e-3, 15e-3, 18e-3)
#: The paper's sleeve-thickness range (m).
PAPER_SLEEVE_RANGE = (PAPER_SLEEVE_THICKNESSES[0], PAPER_SLEEVE_THICKNESSES[-1])


def rim_thickness(system: PlanetarySystem) -> float:
    """The ring's rim thickness $h_r$ (m): the thickest sleeve the stage takes."""
    ring = system.gears.ring
    return float(np.asarray(ring.rim_radius - ring.root_radius))


def sleeve_range(system: PlanetarySystem) -> tuple[float, float]:
    """The default study range of the sleeve thickness (m): the paper's 3-18 mm, up to the rim's $h_r$."""
    lo, hi = PAPER_SLEEVE_RANGE
    return lo, min(hi, rim_thickness(system))


def sleeve_thicknesses(system: PlanetarySystem) -> tuple[float, ...]:
    """The paper's Fig. 7 thicknesses the stage takes (those up to its rim thickness, m)."""
    h = rim_thickness(system)
    return tuple(t for t in PAPER_SLEEVE_THICKNESSES if t <= h or is_close_to(t, h))
