"""`calibrate`: fit unknown parameters (error amplitudes) to target load-sharing coefficients.

A nonlinear least-squares problem in the unknowns $x$,

$$\\min_x \\sum_j \\left(\\frac{\\Omega_j(x) - \\Omega_j^*}{\\Omega_j^*}\\right)^2,$$

e.g. a pin-hole error fitted to the paper's Table II row. It is solved by
optimistix's Levenberg–Marquardt on scaled unknowns $z = x / s$ (each of
size about 1), its Jacobian by forward mode (`diffrax.ForwardMode`: one
tangent per unknown), the whole iteration one compiled program per problem.
"""

from collections.abc import Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from .._analysis.evaluate import check_names, evaluate
from .._core.program import program
from .._core.status import STATUS
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, solve_options
from .._system.registry import get_parameter
from .._system.system import PlanetarySystem


class Calibration(eqx.Module):
    """Result of `calibrate`.

    **Fields:** `params`, `outputs` (names); `values` (params,), the fitted
    values (SI); `coefficients` (outputs,) there; `targets` (outputs,);
    `residual`, the root-mean-square relative misfit; `iterations`, the
    Levenberg–Marquardt steps taken; `converged`, whether its step and
    misfit change met `tol` within `max_iterations`; `status`, a
    `jaxgear.STATUS`: `successful` unless the solve at the fitted values
    failed.
    """

    params: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)
    values: np.ndarray
    coefficients: np.ndarray
    targets: np.ndarray
    residual: float
    iterations: int
    converged: bool
    status: STATUS


def calibrate(
    system: PlanetarySystem,
    targets: dict[str, float],
    params: Sequence[str] = ("pin_tangential",),
    *,
    initial=None,
    scale=None,
    max_iterations: int = 40,
    tol: float = 1e-10,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> Calibration:
    """Fit the named parameters so that `load_sharing` reproduces `targets`.

    **Arguments:**

    - `targets`, `{output: value}` (e.g. `{"external": 1.058, "internal": 1.073}`, the paper's Table II t = 6 mm row).
    - `params`, the unknowns (names of `PARAMETERS`).
    - `initial` (default the system's values).
    - `scale`, the typical size of each unknown (default `|initial|`, or 1e-5 m where that is 0), so the solver works on O(1) variables.
    - `max_iterations` of Levenberg–Marquardt.
    - `tol`, its relative and absolute tolerance on the scaled unknowns' step and on the
      misfit's change (optimistix's `rtol` and `atol`).
    - `method`, `periods`, `rigid_ring`: as `load_sharing` (differentiated in forward mode
      unless `method` names its own adjoint).

    **Returns:** a `Calibration`.

    **Raises:** `ValueError` for an unknown parameter or output, or an `initial` of the wrong shape.
    """
    options = solve_options(method, periods, rigid_ring, system)
    params, outputs = check_names(tuple(params), tuple(targets))
    target = jnp.asarray([float(targets[o]) for o in outputs])
    x0 = np.array(
        [float(np.asarray(get_parameter(system, p))) for p in params]
        if initial is None
        else np.atleast_1d(np.asarray(initial, dtype=np.float64))
    )
    if x0.shape != (len(params),):
        raise ValueError(f"initial has shape {x0.shape}; it must have one value per parameter {params}.")
    sc = np.where(np.abs(x0) > 0, np.abs(x0), 1e-5) if scale is None else np.asarray(scale, dtype=np.float64)
    if int(max_iterations) < 1:
        raise ValueError(f"max_iterations={max_iterations!r} is invalid: it must be >= 1.")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol={tol!r} is invalid: it must be finite and > 0.")
    # Few unknowns: forward mode.
    options = options.with_fundamental(system).with_adjoint("forward", override=False)
    problem = (params, outputs, options, int(max_iterations), float(tol))
    z, c, status, result, steps = _fit(system, jnp.asarray(x0 / sc), jnp.asarray(sc), target, problem)
    misfit = (np.asarray(c) - np.asarray(target)) / np.asarray(target)
    return Calibration(
        params,
        outputs,
        np.asarray(z) * sc,
        np.asarray(c),
        np.asarray(target),
        float(np.sqrt(np.mean(misfit**2))),
        int(steps),
        bool(result == optx.RESULTS.successful),
        status,
    )


def _misfit(system, z, scale, target, params, outputs, options):
    # The relative misfit of every output, and (coefficients, status) as aux.
    c, status = evaluate(system, scale * z, params, outputs, options)
    return (c - target) / target, (c, status)


@program  # one compiled fit per problem (parameters, outputs, solve settings, budget)
def _fit(system, z0, scale, target, problem):
    params, outputs, options, max_steps, tol = problem
    solver = optx.LevenbergMarquardt(rtol=tol, atol=tol)
    sol = optx.least_squares(
        lambda z, _: _misfit(system, z, scale, target, params, outputs, options),
        solver,
        z0,
        has_aux=True,
        max_steps=max_steps,
        throw=False,
    )
    c, status = sol.aux
    return sol.value, c, status, sol.result, sol.stats["num_steps"]
