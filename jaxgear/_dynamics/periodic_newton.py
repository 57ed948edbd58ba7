"""Newton shooting for the periodic orbit when teeth may separate (the map is not affine)."""

import diffrax
import jax
import jax.numpy as jnp

from .._core.linalg import solve
from .grid import time_grid
from .model import PlanetaryModel

NEWTON_ITERATIONS = 8
NEWTON_TOL = 1e-12  # relative size of the shooting defect


def vector_map(model, y, window, steps_per_period, solver, adjoint):
    # Nonlinear one-window map (tooth separation), for Newton shooting.
    grid = time_grid(model, window, steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field),
        solver,
        0.0,
        float(window),
        None,
        y,
        stepsize_controller=diffrax.StepTo(grid),
        max_steps=grid.shape[0],
        adjoint=adjoint,
        throw=False,
    )
    assert sol.ys is not None
    return sol.ys[-1]


def window_march(model, y, window, ts, steps_per_period, solver, adjoint):
    # March one window from y, with the force integrals, saving at ts.
    n = model.layout.size
    n_p = model.layout.n_planets

    def field(t, z, args):
        dy, f_s, f_r = model.field_and_forces(t, z[: 2 * n])
        return jnp.concatenate([dy, f_s, f_r])

    grid = time_grid(model, window, steps_per_period)
    z0 = jnp.concatenate([y, jnp.zeros(2 * n_p, dtype=y.dtype)])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        solver,
        0.0,
        float(window),
        None,
        z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([ts, jnp.array([float(window)], dtype=y.dtype)])),
        stepsize_controller=diffrax.StepTo(grid),
        max_steps=grid.shape[0],
        adjoint=adjoint,
        throw=False,
    )
    return sol


def newton_orbit(model: PlanetaryModel, y0, window: int, ts, steps_per_period: int, solver, adjoint):
    """Newton shooting on $P(y) - y = 0$ from `y0` (the contact-kept orbit), then one marched window.

    The Jacobian is the variational (monodromy) matrix of the nonlinear field at
    the current iterate, by forward mode through the solve (`diffrax.ForwardMode`),
    solved without LAPACK. Returns `(ys, integrals, defect, phi, result, num_steps)`:
    the window's states at `ts`, the force integrals, the relative shooting
    defect, the monodromy matrix at the orbit, the march's result and steps.
    """
    n = model.layout.size
    eye = jnp.eye(2 * n, dtype=y0.dtype)
    fwd = diffrax.ForwardMode()

    def p_map(y):
        return vector_map(model, y, window, steps_per_period, solver, fwd)

    def newton(_, y):
        r = p_map(y) - y
        jac = jax.jacfwd(p_map)(y)
        return y - solve(jac - eye, r)

    y_star = jax.lax.fori_loop(0, NEWTON_ITERATIONS, newton, y0)
    defect = jnp.linalg.norm(p_map(y_star) - y_star) / jnp.maximum(jnp.linalg.norm(y_star), 1e-300)
    march = window_march(model, y_star, window, ts, steps_per_period, solver, adjoint)
    assert march.ys is not None
    ys = march.ys[:-1, : 2 * n]
    integrals = march.ys[-1, 2 * n :]
    phi = jax.jacfwd(p_map)(y_star)
    return ys, integrals, defect, phi, march.result, march.stats["num_steps"]
