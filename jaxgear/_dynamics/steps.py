"""How many steps a mesh period takes: from the stage's fastest mode, not a fixed count.

The solvers step on a fixed grid (`grid.time_grid`). An explicit Runge-Kutta
step $h$ on a mode of angular frequency $\\omega$ and damping ratio $\\zeta$
is stable while $h\\omega$ lies in the method's stability region: for Tsit5
with $\\zeta = 0.02$ up to $h\\omega \\approx 2.15$; on the imaginary axis its
amplification $|R(ih\\omega)|$ exceeds 1 by 1.3e-4 at $h\\omega = 1$, less
than a damping ratio of 1e-4 takes off per step. A fixed count per mesh
period makes $h$ grow with the mesh period: at low speed the stage's
fastest mode (a few kHz) is no longer resolved and the solve diverges.

The rule (`steps_per_period`): the smallest $128 \\cdot 2^k$ steps per mesh
period with $h\\,\\hat\\omega \\le$ `STEP_LIMIT` = 1, where $\\hat\\omega$ bounds
the fastest mode from above: the highest natural frequency of the stage with
its meshes at their cycle-mean stiffness and the ring rigid (a flexible ring
only lowers it), times $\\sqrt 2$ (a spur mesh's stiffness stays within twice
its cycle mean for contact ratios between 1 and 2). Powers of two keep the
compiled programs few: each count is one program. At most `MAX_STEPS_PER_PERIOD` = 4096
(on the paper's stage, down to about 30 rpm). At the paper's speed
(1500 rpm) $h\\hat\\omega = 0.42$ at 128 steps, so the rule gives 128 there
and at every faster speed.
"""

import math

import jax
import numpy as np
from jax.core import Tracer

from .._core.checks import concrete_values
from .._core.memo import memoised
from .._core.program import program
from .._system.kinematics import mesh_period
from .._system.lumped_stage import lumped_stage
from .._system.system import PlanetarySystem
from .matrices import stage_matrices

_stage_matrices = program(stage_matrices)
STEP_LIMIT = 1.0  # h * the fastest mode's bound, at most
MIN_STEPS_PER_PERIOD = 128  # steps per mesh period at least: the mesh excitation's resolution
MAX_STEPS_PER_PERIOD = 4096  # and at most (32x the cost): slower stages give their own count
_MESH_PEAK = math.sqrt(2.0)  # a mesh's stiffness over its cycle mean, at most (spur, 1 <= eps <= 2)


def _mode_inputs(system: PlanetarySystem) -> tuple:
    # What the fastest mode reads: the gears, elastic constants and tooth model (the mesh
    # stiffness), the members (masses, supports, bearings); not the ring structure (rigid
    # here), the speed (the carrier at rest), the load or the errors.
    m = system.material
    return (
        system.gears,
        m.youngs_modulus,
        m.poisson_ratio,
        system.tooth_model,
        system.quadrature_order,
        system.dynamics,
    )


@memoised(size=64, on=_mode_inputs)
def _fastest_mode(system: PlanetarySystem) -> float:
    m, k = _stage_matrices(lumped_stage(system, rigid_ring=True))
    m, k = np.asarray(m, dtype=np.float64), np.asarray(k, dtype=np.float64)
    w2 = np.linalg.eigvalsh(k / np.sqrt(np.outer(m, m)))
    return float(np.sqrt(max(float(w2.max()), 0.0)))


def fastest_mode_bound(system: PlanetarySystem) -> float:
    """$\\hat\\omega$ (rad/s): an upper bound on the stage's fastest natural frequency (see the module)."""
    return _MESH_PEAK * _fastest_mode(system)


def step_count(omega_hat: float, period: float, minimum: int = MIN_STEPS_PER_PERIOD) -> int:
    """The smallest `minimum` $\\cdot 2^k$ with `period` / steps $\\cdot$ `omega_hat` $\\le$ `STEP_LIMIT`,
    at most `MAX_STEPS_PER_PERIOD` (a slower stage then fails its solve, `STATUS.nonfinite`,
    and takes a count of its own, `Periodic(steps_per_period=...)`)."""
    need = omega_hat * period / STEP_LIMIT
    steps = int(minimum)
    while steps < need and steps < MAX_STEPS_PER_PERIOD:
        steps *= 2
    return max(int(minimum), min(steps, MAX_STEPS_PER_PERIOD))


def steps_per_period(system: PlanetarySystem, minimum: int = MIN_STEPS_PER_PERIOD) -> int:
    """Solver steps per mesh period for `system` by the rule of this module.

    `minimum` where the system is traced (its speed and stiffnesses are not numbers yet: an entry
    point that traces a design reads the count from the concrete one first).
    """
    period = concrete_values(mesh_period(system))
    if period is None or not _is_concrete(system):
        return int(minimum)
    return step_count(fastest_mode_bound(system), float(np.max(period)), minimum)


def _is_concrete(system: PlanetarySystem) -> bool:
    return not any(isinstance(x, Tracer) for x in jax.tree_util.tree_leaves(system))
