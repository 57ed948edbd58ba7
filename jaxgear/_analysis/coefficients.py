"""Dynamic load-sharing coefficients and the dynamic factor (paper §III.C; Kahraman 1994).

Per planet $n$ and mesh, $b_n(t) = N F_n(t) / \\sum_j F_j(t)$ over the
steady-state window.

- max-based (the paper's, and jaxgear's headline `external` / `internal`):
  $\\Omega = \\max_n \\max_t b_n(t)$, on the saved grid;
- mean-based: $N \\max_n \\bar F_n / \\sum_j \\bar F_j$ with exact time means;
- peak-based (Kahraman 1994): $N \\max_n \\hat F_n / \\sum_j \\hat F_j$,
  $\\hat F_n = \\max_t F_n(t)$;
- dynamic factor: $\\max_{n,t} F_n(t) / F_{ref}$, $F_{ref} = T_{in}/(N r_{b,s})$.

`smooth_max` (log-sum-exp at a stated temperature) is offered for
optimisation objectives; it is never the reported value.
"""

import equinox as eqx
import jax.numpy as jnp
from jax.scipy.special import logsumexp
from jaxtyping import Array, Bool, Float

from .._core.program import compile_ahead, program
from .._core.status import STATUS
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, SolveOptions, solve_plan, to_method
from .._dynamics.simulation import Simulation
from .._system.system import PlanetarySystem

Scalar = Float[Array, ""]

UNLOADED = 1e-9  # total mesh load below this fraction of the nominal counts as none


def smooth_max(values: Array, temperature: float | Array) -> Array:
    """$T\\log\\frac{1}{n}\\sum e^{v/T}$: a smooth lower-or-equal stand-in for $\\max v$ (exact as $T\\to 0$)."""
    v = jnp.ravel(values)
    return temperature * (logsumexp(v / temperature) - jnp.log(v.shape[0]))


class LoadSharing(eqx.Module):
    """Load-sharing coefficients of both meshes.

    **Fields:** `external`, `internal` (max-based, the paper's definition);
    `per_planet_external`, `per_planet_internal` (planets,), $\\max_t b_n$;
    `mean_based_external`, `mean_based_internal`; `peak_based_external`,
    `peak_based_internal`; `dynamic_factor_external`,
    `dynamic_factor_internal`; `unloaded_external`, `unloaded_internal`:
    fraction of saved instants at which every mesh of that kind was
    unloaded (teeth apart; left out of the max-based values); `status`, a
    `jaxgear.STATUS` (the simulation's, or `STATUS.never_loaded` when a
    mesh is never loaded); `contact_lost`;
    `simulation` (the `Simulation` they come from).
    """

    external: Scalar
    internal: Scalar
    per_planet_external: Float[Array, " planets"]
    per_planet_internal: Float[Array, " planets"]
    mean_based_external: Scalar
    mean_based_internal: Scalar
    peak_based_external: Scalar
    peak_based_internal: Scalar
    dynamic_factor_external: Scalar
    dynamic_factor_internal: Scalar
    unloaded_external: Scalar
    unloaded_internal: Scalar
    status: STATUS
    contact_lost: Bool[Array, ""]
    simulation: Simulation

    @property
    def message(self) -> str:
        """What happened, in words (eager)."""
        if bool(self.status == self.simulation.status):
            return self.simulation.message
        return STATUS[self.status]


@program  # one XLA call instead of ~30 eager ops
def coefficients(sim: Simulation) -> LoadSharing:
    """Load-sharing coefficients from a `Simulation`'s steady-state window."""
    n_p = sim.mesh_forces_sun.shape[-1]
    f_ref = sim.model.force_scale

    def one(f, f_mean):
        # Instants where the mesh carries no load at all (every planet's teeth
        # apart, with tooth separation) have no sharing ratio: left out.
        total = jnp.sum(f, axis=-1, keepdims=True)
        loaded = total > UNLOADED * n_p * f_ref
        b = jnp.where(loaded, n_p * f / jnp.where(loaded, total, 1.0), 0.0)
        per_planet = jnp.max(b, axis=0)
        peaks = jnp.max(f, axis=0)
        return (
            jnp.where(jnp.any(loaded), jnp.max(per_planet), jnp.nan),
            per_planet,
            n_p * jnp.max(f_mean) / jnp.sum(f_mean),
            n_p * jnp.max(peaks) / jnp.sum(peaks),
            jnp.max(f) / f_ref,
            # Counted, not averaged: exactly 0 when every instant is loaded (under
            # jit a mean is a sum times a rounded 1/n, and 1 - mean was -7e-9).
            jnp.sum(~loaded).astype(f.dtype) / loaded.size,
        )

    ext = one(sim.mesh_forces_sun, sim.mean_force_sun)
    itn = one(sim.mesh_forces_ring, sim.mean_force_ring)
    return LoadSharing(
        external=ext[0],
        internal=itn[0],
        per_planet_external=ext[1],
        per_planet_internal=itn[1],
        mean_based_external=ext[2],
        mean_based_internal=itn[2],
        peak_based_external=ext[3],
        peak_based_internal=itn[3],
        dynamic_factor_external=ext[4],
        dynamic_factor_internal=itn[4],
        unloaded_external=ext[5],
        unloaded_internal=itn[5],
        status=STATUS.where(
            (sim.status == STATUS.successful) & ~(jnp.isfinite(ext[0]) & jnp.isfinite(itn[0])),
            STATUS.never_loaded,
            sim.status,
        ),
        contact_lost=sim.contact_lost,
        simulation=sim,
    )


def load_sharing(
    system: PlanetarySystem,
    *,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
    fundamental: int | None = None,
    throw: bool = False,
) -> LoadSharing:
    """Dynamic load-sharing coefficients of `system` (a `PlanetarySystem`).

    **Arguments:** as `simulate`'s:

    - `system`.
    - `method`: `jaxgear.Periodic()` (default, the periodic orbit) or
      `jaxgear.Transient(periods=...)` (a transient march), each with its
      integration settings, e.g. `jaxgear.Periodic(steps_per_period=64)`.
    - `periods`: the window in mesh periods (default one fundamental period).
    - `rigid_ring`: ring without its structural compliance.
    - `fundamental`: the fundamental period in mesh periods (give it when `system` is traced).
    - `throw`: raise on failure instead of returning a `status`.

    **Returns:** a `LoadSharing`. Differentiable in every float leaf of
    `system`, e.g.
    `jax.grad(lambda t: load_sharing(paper_system(sleeve_thickness=t)).internal)(6e-3)`.
    """
    options = SolveOptions(to_method(method), periods, rigid_ring, fundamental)
    method, settings = solve_plan(system, options, throw)
    # The coefficients' program compiles beside the solve's on a first call (`compile_ahead`).
    return compile_ahead(
        lambda: coefficients(method.solve(system, settings)), ("load_sharing", system, method, settings)
    )
