"""Periodic steady state by shooting with the monodromy matrix (DESIGN.md §2.6).

With the teeth in contact the model is linear with periodic coefficients,
$y' = A(\\tau)\\,y + g(\\tau)$, both of period $T$ = the fundamental period of
the excitation (`fundamental_period`: mesh phasing, bolt passing, run-out).
The map over one period is affine, $y(T) = \\Phi\\,y(0) + c$, so the periodic
orbit is one linear solve, $(I - \\Phi)\\,y^* = c$, with no transient to
march through. $\\Phi$ and $c$ come from one diffrax solve of the matrix
state $[\\,\\Phi(\\tau) \\mid c(\\tau)\\,]$ (2·dof homogeneous columns and one
forced column) on the same jump-aligned grid as the transient march; the
states in the window are then $\\Phi(\\tau)\\,y^* + c(\\tau)$ and the exact
force means come from integral rows carried in the same solve.

The eigenvalues of $\\Phi$ are the Floquet multipliers: the orbit is
parametrically stable when all lie inside the unit circle. Inside jit the
spectral radius is estimated by repeated squaring (no LAPACK call in the
solve's XLA program, see `_linalg`); `Simulation.floquet_multipliers()`
gives all of them eagerly. A solve whose radius is not below 1 has status 3.

With tooth separation on, the map is not affine: Newton shooting on
$P(y) - y = 0$, its Jacobian the variational (monodromy) matrix of the
nonlinear field at the current iterate, started from the contact-kept orbit.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

from ._linalg import solve
from ._model import PlanetaryModel
from ._solve import Simulation, time_grid, window_simulation

NEWTON_ITERATIONS = 8
NEWTON_TOL = 1e-12  # relative size of the shooting defect


def spectral_radius(a, squarings: int = 12):
    """$\\rho(A) \\approx \\|A^{2^m}\\|^{1/2^m}$ by `squarings` = m normalised squarings (pure jnp).

    Relative error of order $\\log(\\kappa)/2^m$, with $\\kappa$ the eigenvector
    condition number: $10^{-3}$-ish for m = 12, enough to tell stable from
    unstable away from the boundary.
    """
    a = jax.lax.stop_gradient(a)
    nrm = jnp.linalg.norm(a)
    b = a / nrm
    log_s = jnp.log(nrm)
    for _ in range(squarings):
        b = b @ b
        nrm = jnp.linalg.norm(b)
        b = b / jnp.where(nrm > 0, nrm, 1.0)
        log_s = 2 * log_s + jnp.log(nrm)
    return jnp.exp(log_s / 2**squarings)


def _monodromy_solve(model, window, ts, steps_per_period, solver, adjoint):
    # One solve of the matrix state: rows (x, v, integral F_sun, integral F_ring),
    # columns (2·dof homogeneous, 1 forced).
    n = model.layout.size
    n_p = model.layout.n_planets
    cols = 2 * n + 1
    dtype = model.mass.dtype
    forced = jnp.zeros(cols, dtype=dtype).at[-1].set(1.0)

    def field(t, z, args):
        dx, dv, f_s, f_r = model.affine_field(t, z[:n], z[n: 2 * n], forced)
        return jnp.concatenate([dx, dv, f_s, f_r])

    z0 = jnp.concatenate([jnp.eye(2 * n, cols, dtype=dtype), jnp.zeros((2 * n_p, cols), dtype=dtype)])
    grid = time_grid(model, window, steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, 0.0, float(window), None, z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([ts, jnp.array([float(window)], dtype=dtype)])),
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )
    return sol


def _vector_map(model, y, window, steps_per_period, solver, adjoint):
    # Nonlinear one-window map (tooth separation), for Newton shooting.
    grid = time_grid(model, window, steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field), solver, 0.0, float(window), None, y,
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )
    return sol.ys[-1]


def _window_march(model, y, window, ts, steps_per_period, solver, adjoint):
    # March one window from y, with the force integrals, saving at ts.
    n = model.layout.size
    n_p = model.layout.n_planets

    def field(t, z, args):
        dy, f_s, f_r = model.field_and_forces(t, z[: 2 * n])
        return jnp.concatenate([dy, f_s, f_r])

    grid = time_grid(model, window, steps_per_period)
    z0 = jnp.concatenate([y, jnp.zeros(2 * n_p, dtype=y.dtype)])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, 0.0, float(window), None, z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([ts, jnp.array([float(window)], dtype=y.dtype)])),
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )
    return sol


@eqx.filter_jit
def _periodic(system, window, saves_per_period, steps_per_period, solver, tooth_separation, rigid_ring,
              adjoint, throw) -> Simulation:
    model = PlanetaryModel(system, rigid_ring=rigid_ring, tooth_separation=tooth_separation)
    n = model.layout.size
    dtype = model.mass.dtype
    ts = (jnp.arange(window * saves_per_period, dtype=dtype) + 0.5) / saves_per_period

    sol = _monodromy_solve(model, window, ts, steps_per_period, solver, adjoint)
    z1 = sol.ys[-1]
    phi, c = z1[: 2 * n, : 2 * n], z1[: 2 * n, -1]
    eye = jnp.eye(2 * n, dtype=dtype)
    y_star = solve(eye - phi, c)
    result, num_steps = sol.result, sol.stats["num_steps"]

    if not tooth_separation:
        aug = jnp.concatenate([y_star, jnp.ones(1, dtype=dtype)])
        ys = sol.ys[:-1, : 2 * n, :] @ aug
        integrals = z1[2 * n:, :] @ aug
        defect = jnp.zeros((), dtype=dtype)
    else:
        # Newton shooting from the contact-kept orbit; Jacobian by forward mode
        # through the solve (diffrax.ForwardMode), solved without LAPACK.
        fwd = diffrax.ForwardMode()

        def p_map(y):
            return _vector_map(model, y, window, steps_per_period, solver, fwd)

        def newton(_, y):
            r = p_map(y) - y
            jac = jax.jacfwd(p_map)(y)
            return y - solve(jac - eye, r)

        y_star = jax.lax.fori_loop(0, NEWTON_ITERATIONS, newton, y_star)
        defect = jnp.linalg.norm(p_map(y_star) - y_star) / jnp.maximum(jnp.linalg.norm(y_star), 1e-300)
        march = _window_march(model, y_star, window, ts, steps_per_period, solver, adjoint)
        ys = march.ys[:-1, : 2 * n]
        integrals = march.ys[-1, 2 * n:]
        result, num_steps = march.result, num_steps + march.stats["num_steps"]
        phi = jax.jacfwd(p_map)(y_star)

    radius = spectral_radius(phi)
    finite = jnp.all(jnp.isfinite(ys)) & jnp.all(jnp.isfinite(phi))
    ok = finite & (defect < 1e3 * NEWTON_TOL) if tooth_separation else finite
    status = jnp.where(result == diffrax.RESULTS.successful,
                       jnp.where(ok, jnp.where(radius < 1.0, 0, 3), 2), 1)
    if throw:
        ys = eqx.error_if(ys, status != 0, "simulate(method='periodic'): the periodic solve failed "
                          "(non-finite state, unconverged shooting or a Floquet multiplier >= 1).")
    return window_simulation(model, ts, ys, integrals, 0.0, float(window), transient_periods=0,
                             num_steps=num_steps, result=result, status=status, monodromy=phi,
                             floquet_radius=radius, method="periodic")
