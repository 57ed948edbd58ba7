"""`Simulation`: the steady-state window of a solve, and how it is assembled."""

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from .._core.status import STATUS
from .model import PlanetaryModel

Scalar = Float[Array, ""]


class Simulation(eqx.Module):
    """Result of `simulate`.

    **Fields:**

    - `ts` (times,): vector-field time, mesh periods; `ys` (times, 2·dof):
      vector-field state $(x, dx/d\\tau)$ (nondimensional, see `PlanetaryModel`).
    - `time` (times,): seconds.
    - `mesh_forces_sun`, `mesh_forces_ring` (times, planets): N.
    - `mean_force_sun`, `mean_force_ring` (planets,): exact time means over the
      window (N).
    - `window` (2,): start and end of the steady-state window (mesh periods).
    - `min_deflection_sun`, `min_deflection_ring`: smallest mesh deflection
      seen on the grid (m); negative means the teeth separated.
    - `transient_decay()`: estimated amplitude left of the slowest mode after
      the transient, $e^{-\\sigma_{min} t}$ (modal damping estimate).
    - `num_steps`, `result` (diffrax), `status` (a `jaxgear.STATUS`:
      `successful`, `solver_failed`, `nonfinite`, `unstable` (periodic orbit
      parametrically unstable), `not_closed` (periodic orbit that does not
      close)), `message` (eager, words), `model`.
    - `method`: `"transient"` or `"periodic"`, the method that ran; for periodic solves also
      `monodromy` (2·dof, 2·dof), the one-window map $\\Phi$, and
      `floquet_radius`, its spectral radius; `floquet_multipliers()` (eager).
    """

    ts: Float[Array, " times"]
    ys: Float[Array, "times state"]
    time: Float[Array, " times"]
    mesh_forces_sun: Float[Array, "times planets"]
    mesh_forces_ring: Float[Array, "times planets"]
    mean_force_sun: Float[Array, " planets"]
    mean_force_ring: Float[Array, " planets"]
    window: Float[Array, "2"]
    min_deflection_sun: Scalar
    min_deflection_ring: Scalar
    num_steps: Int[Array, ""]
    result: diffrax.RESULTS
    status: STATUS
    model: PlanetaryModel
    transient_periods: int = eqx.field(static=True)
    monodromy: Float[Array, "state state"] | None = None
    floquet_radius: Scalar | None = None
    method: str = eqx.field(static=True, default="transient")

    def transient_decay(self) -> float:
        """Amplitude left of the slowest mode after the transient, $e^{-\\sigma_{min} t}$ (eager, numpy).

        0 for a periodic solve (no transient: the window starts on the periodic orbit).
        """
        if self.method == "periodic":
            return 0.0
        return float(np.exp(-slowest_decay_rate(self.model) * self.transient_periods))

    def floquet_multipliers(self) -> np.ndarray:
        """Eigenvalues of the one-window map (periodic solves only; eager numpy), by modulus, largest first."""
        if self.monodromy is None:
            raise ValueError(
                "floquet_multipliers: this Simulation is a transient march; "
                "run simulate(..., method='periodic') for the monodromy matrix."
            )
        mu = np.linalg.eigvals(np.asarray(self.monodromy))
        return mu[np.argsort(-np.abs(mu))]

    @property
    def contact_lost(self) -> Array:
        """True where a mesh deflection went negative (tooth separation) on the grid."""
        return (self.min_deflection_sun < 0) | (self.min_deflection_ring < 0)

    @property
    def message(self) -> str:
        """What happened, in words (eager): `STATUS`'s message, with the numbers behind it."""
        text = STATUS[self.status]
        if bool(self.status == STATUS.unstable) and self.floquet_radius is not None:
            return f"{text} (spectral radius {float(self.floquet_radius):.4g})"
        if bool(self.status == STATUS.solver_failed):
            return f"{text}: {diffrax.RESULTS[self.result]}"
        return text


def slowest_decay_rate(model: PlanetaryModel) -> float:
    """Smallest modal decay rate $\\sigma = \\phi^\\top C\\phi / (2\\phi^\\top M\\phi)$ per mesh period (numpy)."""
    k = np.asarray(model.mean_stiffness_matrix())
    b_s, b_r = np.asarray(model.b_sun), np.asarray(model.b_ring)
    c = np.asarray(model.c_lin) + float(model.c_sun) * b_s.T @ b_s + float(model.c_ring) * b_r.T @ b_r
    m = np.asarray(model.mass)
    s = 1.0 / np.sqrt(m)
    _, v = np.linalg.eigh(s[:, None] * k * s[None, :])
    phi = s[:, None] * v
    c_sym = 0.5 * (c + c.T)  # the gyroscopic part does no work
    sigma = np.einsum("im,ij,jm->m", phi, c_sym, phi) / (2.0 * np.einsum("im,i,im->m", phi, m, phi))
    return float(np.min(sigma))


def window_simulation(model: PlanetaryModel, ts, ys, integrals, t_start, t1, **fields) -> Simulation:
    """A `Simulation` from window states `ys` at `ts` and the force integrals over [t_start, t1]."""
    n = model.layout.size
    n_p = model.layout.n_planets
    f_s, f_r, d_s, d_r = model.forces_and_deflections(ts, ys[..., :n], ys[..., n:])
    return Simulation(
        ts=ts,
        ys=ys,
        time=ts * model.time_scale,
        mesh_forces_sun=f_s * model.force_scale,
        mesh_forces_ring=f_r * model.force_scale,
        mean_force_sun=integrals[:n_p] / (t1 - t_start) * model.force_scale,
        mean_force_ring=integrals[n_p:] / (t1 - t_start) * model.force_scale,
        window=jnp.array([t_start, t1], dtype=ys.dtype),
        min_deflection_sun=jnp.min(d_s) * model.displacement_scale,
        min_deflection_ring=jnp.min(d_r) * model.displacement_scale,
        model=model,
        **fields,
    )
