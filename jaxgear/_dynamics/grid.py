"""The time grid: fundamental period of the excitation, stiffness jumps and bolt passings on the step grid.

The mesh stiffness jumps where tooth pairs enter and leave contact; those
times are known from geometry and phasing and repeat every mesh period, so
the solvers step on a fixed grid that contains all of them (`time_grid`,
`diffrax.StepTo`): deterministic, vmappable, cheap to differentiate. (An
adaptive controller with `jump_ts` was tried first; on diffrax 0.7.2 it
occasionally never returned on these thousands of jump times.) The bolt
passings (kinks of the ring stiffness) are put on the grid too.
"""

import fractions
import math
import warnings

import jax.numpy as jnp
import numpy as np

from .._core.checks import concrete_values
from .._core.custom_types import Array
from .._system.system import PlanetarySystem
from .model import PlanetaryModel

JUMP_GAP = 1e-9  # mesh periods


def fundamental_period(system: PlanetarySystem) -> int:
    """Fundamental period of the excitation in mesh periods (an integer).

    Least common multiple of the mesh period (1), the bolt-passing period
    $z_r/n_b$ and, for each member with run-out, its turn relative to the
    carrier ($z_s$, $z_p$, $z_r$ mesh periods for sun, planets, ring; the
    carrier's run-out is static in its own frame). Computed from integers only.

    A run-out that is traced (the system inside `jax.jit` or `jax.vmap` as a whole) cannot be
    read, so it is assumed present; where that lengthens the period a `UserWarning` says so
    (the window, and so the solve, grows with it): pass `fundamental=` to the entry point.
    """
    g = system.gears
    periods = [fractions.Fraction(1), fractions.Fraction(g.ring.n_teeth, system.ring_structure.n_bolts)]
    base = _least_common_multiple(periods)
    err = system.errors
    assumed = []
    # A run-out repeats once per turn of its member relative to the carrier (traced: assume present).
    for name, ecc, teeth in (
        ("sun_eccentricity", err.sun_eccentricity, g.sun.n_teeth),
        ("planet_eccentricity", err.planet_eccentricity, g.planet.n_teeth),
        ("ring_eccentricity", err.ring_eccentricity, g.ring.n_teeth),
    ):
        value = concrete_values(ecc)
        if value is None or np.any(value != 0.0):
            periods.append(fractions.Fraction(teeth))
        if value is None:
            assumed.append(name)
    period = _least_common_multiple(periods)
    if assumed and period > base:
        warnings.warn(
            f"fundamental period: {', '.join(assumed)} traced, so assumed non-zero: {period} mesh "
            f"periods ({base} without run-outs), and the solve's window grows with it; pass "
            "fundamental=jaxgear.fundamental_period(system) of the concrete system to the entry "
            "point (load_sharing, simulate).",
            stacklevel=2,
        )
    return period


def _least_common_multiple(periods: list[fractions.Fraction]) -> int:
    # The fundamental period (mesh periods) of excitations of these periods.
    num = 1
    den = 0
    for p in periods:
        num = num * p.numerator // math.gcd(num, p.numerator)
        den = math.gcd(den, p.denominator)
    period = fractions.Fraction(num, den)
    return int(math.ceil(period)) if period.denominator == 1 else int(period.numerator)


def jump_phases(model: PlanetaryModel) -> Array:
    """Offsets in $[0, 1)$ of every stiffness jump within a mesh period (they repeat every period).

    Pairs enter contact at phase 0 and leave at $\\varepsilon - \\lfloor\\varepsilon\\rfloor$,
    for each planet's sun and ring mesh (phases $\\gamma_{sn}$, $\\gamma_{rn}$).
    """
    out = []
    for table, gamma in ((model.sun_table, model.gamma_sun), (model.ring_table, model.gamma_ring)):
        leave = table.contact_ratio - jnp.floor(table.contact_ratio)
        out += [jnp.mod(-gamma, 1.0), jnp.mod(leave - gamma, 1.0)]
    return jnp.concatenate(out)


def bolt_passings(model: PlanetaryModel, n_periods: int) -> Array:
    """Times (mesh periods) at which each planet passes a bolt, over `[-1 span, n_periods + 2 spans]`.

    The ring stiffness has a kink there (every $z_r/n_b$ mesh periods per planet).
    """
    dtype = model.gamma_sun.dtype
    per_span = model.bolt_span / model.bolt_rate
    j = jnp.arange(-1, n_periods + 2, dtype=dtype)[:, None]
    return jnp.ravel(j * per_span - model.bolt_angle0[None, :] / model.bolt_rate)


def time_grid(
    model: PlanetaryModel, n_periods: int, steps_per_period: int, kinks: Array | None = None
) -> Array:
    """Step times over `n_periods` mesh periods that contain every stiffness jump and bolt passing.

    A uniform grid of `steps_per_period` points per period with the nearest
    point moved onto each event (never a period's first point, so whole
    periods stay on the grid). Strictly increasing while no two distinct
    events share a grid cell; coincident events (in-phase planets) are fine.
    `kinks`: the bolt-passing times to place (default `bolt_passings(model,
    n_periods)`); the periodic solve passes those of a whole window folded
    into one segment.
    """
    m = steps_per_period
    total = n_periods * m
    dtype = model.gamma_sun.dtype
    grid = jnp.arange(total + 1, dtype=dtype) / m
    k = jnp.arange(n_periods, dtype=dtype)[:, None]
    jumps = jnp.ravel(k + jump_phases(model)[None, :])
    kinks = bolt_passings(model, n_periods) if kinks is None else kinks

    def place(grid, times, offset, shift):
        idx = jnp.round(times * m).astype(jnp.int32) + offset
        keep = (idx > 0) & (idx < total) & (idx % m != 0)
        idx = jnp.where(keep, idx, 0)
        return grid.at[idx].set(jnp.where(keep, times + shift, grid[idx]))

    grid = place(grid, kinks, 0, 0.0)
    # A jump is straddled by two points JUMP_GAP apart: no step ends or starts
    # on the wrong side of it, so every step sees one smooth piece. In float32 the
    # gap must stay resolvable at the grid's largest time (it is 1e-9 in float64).
    gap = max(JUMP_GAP, 16 * float(jnp.finfo(dtype).eps) * n_periods)
    grid = place(grid, jumps, 0, -gap)
    return place(grid, jumps, 1, gap)
