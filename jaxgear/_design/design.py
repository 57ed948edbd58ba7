"""Gradient-based design with optax: a constrained sleeve design, and calibration of unknown errors.

`optimise`: the most flexible sleeve that the ring's stiffness requirement
allows. A thinner sleeve shares the load better (paper §IV, Table II) but
softens the ring–planet mesh; the design problem is

$$\\min_{t_{lo} \\le t \\le t_{hi}} \\max_{\\omega \\in \\text{speeds}} \\Omega(t, \\omega)
  \\quad\\text{s.t.}\\quad \\bar k_{rp}(t) \\ge k_{min},$$

with $\\Omega$ a load-sharing coefficient (default the internal, max-based),
$\\bar k_{rp}$ the cycle-mean ring–planet mesh stiffness mid-way between two
bolts. The bounds are a reparametrisation, $t = t_{lo} + (t_{hi} - t_{lo})
\\,\\sigma(u)$, so every iterate respects them; the stiffness constraint is a
quadratic penalty with a stated weight, whose residual violation is
reported. Adam on $u$ with an exponentially decaying step.

`calibrate`: fit unknown parameters (error amplitudes) to target
coefficients, e.g. the paper's Table II row, by least squares with
L-BFGS (`optax.scale_by_lbfgs` directions, an Armijo backtracking search as
`optax.scale_by_backtracking_linesearch`, its trials evaluated by the one
compiled value-and-gradient program) on scaled variables. Both take their
derivatives by forward mode (`jax.jacfwd`, `diffrax.ForwardMode`): one
tangent per unknown.
"""

from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from .._analysis.evaluate import check_names, evaluate
from .._analysis.ring_response import ring_mesh_stiffness
from .._core.program import program
from .._core.status import STATUS
from .._dynamics.grid import fundamental_period
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, solve_keywords, with_adjoint_in
from .._system.ranges import sleeve_range
from .._system.registry import check_value, get_parameter, replace_value
from .._system.system import PlanetarySystem
from .constrained import optimise_design
from .lagrangian import lbfgs_init, lbfgs_update
from .result import ConstrainedDesign


def _forward_value_and_grad(fun):
    # value_and_grad by forward mode for a function of a few variables with aux:
    # one jvp per variable (jax.jacfwd), through diffrax.ForwardMode.
    def with_aux(x):
        value, aux = fun(x)
        return value, (value, aux)

    def value_and_grad(x):
        grad, (value, aux) = jax.jacfwd(with_aux, has_aux=True)(x)
        return (value, aux), grad

    return value_and_grad


class DesignResult(eqx.Module):
    """Result of `optimise`.

    **Fields:** `param` (name); `value`, the optimum (SI); `objective`, the
    worst-case coefficient there; `stiffness`, $\\bar k_{rp}$ there (N/m);
    `min_stiffness`, the limit (N/m) or NaN if none; `violation`,
    $\\max(0, 1 - \\bar k_{rp}/k_{min})$; `bounds`; `history_value`,
    `history_objective` (steps,), the iterates; `status`, a `jaxgear.STATUS`:
    `successful`, else the first failed solve's status met.
    """

    param: str = eqx.field(static=True)
    value: float
    objective: float
    stiffness: float
    min_stiffness: float
    violation: float
    bounds: tuple[float, float]
    history_value: np.ndarray
    history_objective: np.ndarray
    status: STATUS


def design_objective(
    system: PlanetarySystem,
    param: str,
    value,
    *,
    output: str = "internal",
    speeds=None,
    min_stiffness=None,
    penalty: float = 100.0,
    **load_sharing_kwargs,
):
    """`(J, (worst coefficient, stiffness, status))` for `optimise`: the penalised objective at `value`."""
    kwargs = dict(load_sharing_kwargs)
    kwargs.setdefault("fundamental", fundamental_period(system))
    kwargs = tuple(sorted(kwargs.items()))
    s = replace_value(system, param, value)
    if speeds is None:
        coef, status = evaluate(s, jnp.zeros(0), (), (output,), kwargs)
        worst = coef[0]
    else:
        coef, statuses = jax.vmap(lambda w: evaluate(s, jnp.stack([w]), ("input_speed",), (output,), kwargs))(
            jnp.asarray(speeds)
        )
        worst = jnp.max(coef[:, 0])
        # The first speed's failure, if any.
        status = STATUS.successful
        for i in range(len(speeds) - 1, -1, -1):
            item = jax.tree_util.tree_map(lambda a, i=i: a[i], statuses)
            status = STATUS.where(item != STATUS.successful, item, status)
    k = ring_mesh_stiffness(s)
    j = worst
    if min_stiffness is not None:
        j = j + penalty * jnp.maximum(0.0, 1.0 - k / min_stiffness) ** 2
    return j, (worst, k, status)


def optimise(
    system: PlanetarySystem,
    *,
    param: str = "sleeve_thickness",
    bounds=None,
    output: str = "internal",
    speeds=None,
    min_stiffness=None,
    penalty: float | None = None,
    steps: int = 40,
    learning_rate: float = 0.3,
    final_learning_rate: float = 3e-3,
    initial=None,
    variables=None,
    objective=None,
    constraints=(),
    tol: float = 1e-4,
    max_evaluations: int = 120,
    choices=None,
    starts: int = 1,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> "DesignResult | ConstrainedDesign":
    """Minimise the worst-case load-sharing coefficient over `speeds` within `bounds`, subject to
    the ring–planet mesh stiffness $\\bar k_{rp} \\ge$ `min_stiffness` (N/m).

    **Arguments:**

    - `param` (default the sleeve thickness, m) and its `bounds` (default, for the sleeve
      thickness: the paper's range up to the stage's rim thickness, `jaxgear/_system/ranges.py`).
    - `output` (a `LoadSharing` coefficient name).
    - `speeds` (rad/s; default the system's own).
    - `min_stiffness` (N/m, or None for no constraint).
    - `penalty`, the weight of the squared relative violation (default 100).
    - `steps` of Adam, its step decaying from `learning_rate` to `final_learning_rate` (in the reparametrised variable).
    - `initial` (default mid-bounds).
    - other keywords go to `load_sharing` (`method=` default the periodic orbit).

    **Returns:** a `DesignResult`.

    **Several variables, named objectives and constraints:** with
    `variables={name: (lo, hi), ...}`, `objective=` a design term
    (`jaxgear.Coefficient`, `RobustCoefficient`, `SleeveMass`, ...) and
    `constraints=` a sequence of `jaxgear.Limit`s, the augmented-Lagrangian
    solver of `jaxgear/_design/lagrangian.py` runs instead (`initial` a
    `{name: value}` mapping, `tol` its KKT tolerance, `max_evaluations` its
    budget, `penalty` its first $\\mu$, `choices` integer choices to
    enumerate, e.g. `{"n_bolts": (16, 24)}`, `starts` its start points; the
    single-variable keywords unused)
    and a `ConstrainedDesign` is returned.

    **Raises:** `ValueError` for an unknown `param` or `output`, bounds or an
    initial value outside them, or a non-positive `min_stiffness`.
    """
    load_sharing_kwargs = solve_keywords(method, periods, rigid_ring, system)
    if variables is not None:
        if objective is None:
            raise ValueError(
                "objective=None is invalid with variables=: give a design term (e.g. jg.Coefficient())."
            )
        return optimise_design(
            system,
            variables,
            objective,
            constraints,
            initial=initial,
            tol=tol,
            max_evaluations=max_evaluations,
            penalty=10.0 if penalty is None else penalty,
            choices=choices,
            starts=starts,
            **load_sharing_kwargs,
        )
    if objective is not None or constraints:
        raise ValueError("objective= and constraints= need variables={name: (lower, upper)}.")
    penalty = 100.0 if penalty is None else penalty
    check_names((param,), (output,))
    if bounds is None:
        if param != "sleeve_thickness":
            raise ValueError(f"bounds=None is invalid for param={param!r}: give (lower, upper) in SI units.")
        bounds = sleeve_range(system)
    lo, hi = float(bounds[0]), float(bounds[1])
    check_value(param, lo)
    if not hi > lo:
        raise ValueError(f"bounds={bounds!r} is invalid: the upper bound must exceed the lower.")
    if min_stiffness is not None and not float(min_stiffness) > 0:
        raise ValueError(f"min_stiffness={min_stiffness!r} is invalid: it must be > 0 (N/m).")
    if int(steps) < 1:
        raise ValueError(f"steps={steps!r} is invalid: it must be >= 1.")
    x0 = 0.5 * (lo + hi) if initial is None else float(initial)
    if not lo < x0 < hi:
        raise ValueError(f"initial={x0!r} is invalid: it must lie strictly inside bounds {bounds!r}.")

    # One parameter: forward mode (one tangent) is the cheap derivative. The
    # fundamental period is read here, from the concrete system.
    load_sharing_kwargs = with_adjoint_in(load_sharing_kwargs, "forward", override=False)
    load_sharing_kwargs.setdefault("fundamental", fundamental_period(system))
    problem = (param, lo, hi, output, min_stiffness, penalty, tuple(sorted(load_sharing_kwargs.items())))
    speeds_arg = None if speeds is None else jnp.asarray(speeds, dtype=jnp.result_type(float))

    def grad_fn(u):
        return _design_value_and_grad(system, u, speeds_arg, problem)

    def to_value(u):
        return lo + (hi - lo) * jax.nn.sigmoid(u)

    decay = (final_learning_rate / learning_rate) ** (1.0 / max(steps - 1, 1))
    opt = optax.adam(optax.exponential_decay(learning_rate, 1, decay))
    u = jnp.asarray(np.log((x0 - lo) / (hi - x0)))
    state = opt.init(u)
    hist_v, hist_j = [], []
    status = STATUS.successful
    best = None
    for _ in range(steps):
        (j, (worst, k, st)), g = grad_fn(u)
        v = float(to_value(u))
        hist_v.append(v)
        hist_j.append(float(j))
        if bool(st != STATUS.successful) and bool(status == STATUS.successful):
            status = st
        if best is None or float(j) < best[0]:
            best = (float(j), v, float(worst), float(k))
        updates, state = opt.update(g, state, u)
        u = optax.apply_updates(u, updates)
    assert best is not None  # steps >= 1
    _, v, worst, k = best
    k_min = float("nan") if min_stiffness is None else float(min_stiffness)
    viol = 0.0 if min_stiffness is None else max(0.0, 1.0 - k / k_min)
    return DesignResult(param, v, worst, k, k_min, viol, (lo, hi), np.array(hist_v), np.array(hist_j), status)


def _design_loss(system, u, speeds, problem):
    param, lo, hi, output, min_stiffness, penalty, kwargs = problem
    value = lo + (hi - lo) * jax.nn.sigmoid(u)
    return design_objective(
        system,
        param,
        value,
        output=output,
        speeds=speeds,
        min_stiffness=min_stiffness,
        penalty=penalty,
        **dict(kwargs),
    )


@program  # module level: one compiled program for every optimise call on the same problem
def _design_value_and_grad(system, u, speeds, problem):
    return _forward_value_and_grad(lambda u: _design_loss(system, u, speeds, problem))(u)


class Calibration(eqx.Module):
    """Result of `calibrate`.

    **Fields:** `params`, `outputs` (names); `values` (params,), the fitted
    values (SI); `coefficients` (outputs,) there; `targets` (outputs,);
    `residual`, the root-mean-square relative misfit; `iterations`;
    `status`, a `jaxgear.STATUS`.
    """

    params: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)
    values: np.ndarray
    coefficients: np.ndarray
    targets: np.ndarray
    residual: float
    iterations: int
    status: STATUS


def calibrate(
    system: PlanetarySystem,
    targets: dict[str, float],
    params: Sequence[str] = ("pin_tangential",),
    *,
    initial=None,
    scale=None,
    max_iterations: int = 40,
    tol: float = 1e-12,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> Calibration:
    """Fit the named parameters so that `load_sharing` reproduces `targets`.

    **Arguments:**

    - `targets`, `{output: value}` (e.g. `{"external": 1.058, "internal": 1.073}`, the paper's Table II t = 6 mm row).
    - `params`, the unknowns (names of `PARAMETERS`).
    - `initial` (default the system's values).
    - `scale`, the typical size of each unknown (default `|initial|`, or 1e-5 m where that is 0), so the optimiser works on O(1) variables.
    - `max_iterations` of L-BFGS.
    - `tol`, stop when the mean squared relative misfit falls below it.
    - other keywords go to `load_sharing` (`method=` default the periodic orbit).

    **Returns:** a `Calibration`.
    """
    load_sharing_kwargs = solve_keywords(method, periods, rigid_ring, system)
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
    kwargs = dict(load_sharing_kwargs)
    kwargs.setdefault("fundamental", fundamental_period(system))
    kwargs = with_adjoint_in(kwargs, "forward", override=False)  # few unknowns: forward mode
    kwargs = tuple(sorted(kwargs.items()))

    scale_arg = jnp.asarray(sc)

    def value_and_grad(z):
        return _misfit_value_and_grad(system, z, scale_arg, target, params, outputs, kwargs)

    z = jnp.asarray(x0 / sc)
    state = lbfgs_init(z)
    rate = 1.0
    (loss, (c, st)), g = value_and_grad(z)
    it = 0
    for it in range(1, max_iterations + 1):
        if bool(st != STATUS.successful) or float(loss) < tol:
            break
        direction, state = lbfgs_update(g, state, z)
        z, ((loss, (c, st)), g), rate = _backtrack(value_and_grad, z, float(loss), g, -direction, rate)
    values = np.asarray(z) * sc
    return Calibration(
        params, outputs, values, np.asarray(c), np.asarray(target), float(np.sqrt(loss)), it, st
    )


def _misfit(system, z, scale, target, params, outputs, kwargs):
    c, status = evaluate(system, scale * z, params, outputs, kwargs)
    return jnp.mean(((c - target) / target) ** 2), (c, status)


@program  # module level: compiled once for every calibrate call on the same problem
def _misfit_value_and_grad(system, z, scale, target, params, outputs, kwargs):
    return _forward_value_and_grad(lambda z: _misfit(system, z, scale, target, params, outputs, kwargs))(z)


def _backtrack(value_and_grad, z, loss, grad, direction, rate):
    """Armijo backtracking along `direction` from `z`, as `optax.scale_by_backtracking_linesearch`
    (the first trial at `min(1.5 rate, 1)`, then x0.8, at most 21 trials, slope tolerance 1e-4).

    Every trial is an evaluation of the compiled value-and-gradient program, whose gradient
    the accepted trial hands to the next L-BFGS step: one compiled solve per problem (optax's
    own search runs a value-only solve of its own, a second program, compiled inside its
    while loop). Returns `(z, value_and_grad(z), rate)` of the last trial.
    """
    slope = float(jnp.vdot(direction, grad))
    rate = min(1.5 * rate, 1.0)
    for k in range(21):
        if k:
            rate *= 0.8
        trial = z + rate * direction
        out = value_and_grad(trial)
        excess = float(out[0][0]) - loss - 1e-4 * rate * slope
        if excess <= 0.0:  # NaN: not accepted
            break
    return trial, out, rate
