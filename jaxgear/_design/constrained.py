"""Constrained design over several variables: an augmented Lagrangian around optax's L-BFGS.

The problem, over named parameters $x$ (`jaxgear.PARAMETERS`) within bounds,

$$\\min_{l \\le x \\le u} f(x) \\quad \\text{s.t.} \\quad g_i(x) \\le 0,$$

with $f$ a design term (`terms.py`) and each $g_i$ a `Limit` in relative
form. Variables are scaled to $s \\in [0, 1]$ and the bounds are a
reparametrisation $s = (1 + \\sin v)/2$: every iterate is inside, and a
bound is a stationary point in $v$ (reached in a few quasi-Newton steps, not
approached asymptotically). The objective is scaled by its gradient's size
at the start, so its slope is O(1) in $s$.

Outer loop (Powell–Hestenes–Rockafellar augmented Lagrangian for
inequalities; Nocedal & Wright, *Numerical Optimization*, 2nd ed., §17.4):

$$L_A(s; \\lambda, \\mu) = f(s) + \\frac{1}{2\\mu}\\sum_i
   \\left(\\max(0, \\lambda_i + \\mu g_i(s))^2 - \\lambda_i^2\\right),$$

minimised over $v$ by `optax.scale_by_lbfgs` directions with a backtracking
(Armijo) line search, then $\\lambda_i \\leftarrow \\max(0, \\lambda_i + \\mu
g_i)$, and $\\mu \\leftarrow 10\\mu$ where the violation did not fall by 4×.
Converged when the KKT residual, in the scaled problem,

$$\\max\\Big(\\big\\|P_{[0,1]}\\big(s - \\nabla f - \\textstyle\\sum_i \\lambda_i \\nabla g_i\\big) - s\\big\\|_\\infty,\\
   \\max_i g_i^+,\\ \\max_i |\\lambda_i g_i|\\Big),$$

is below `tol`. Every evaluation is one forward-mode pass (value and
gradient of every term, `jax.jacfwd` through `diffrax.ForwardMode`): one
load-sharing solve when a term is dynamic (and `n_samples` for a robust
coefficient), counted in the result.
"""

import dataclasses
import itertools
from collections.abc import Mapping, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from scipy.stats import qmc

from .._analysis.coefficients import load_sharing
from .._analysis.evaluate import check_names
from .._core.program import program
from .._core.status import DESIGN_STATUS, STATUS
from .._dynamics.grid import fundamental_period
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, solve_keywords, with_adjoint_in
from .._system.registry import check_value, get_parameter, replace_values
from .._system.system import PlanetarySystem
from .terms import Limit, RobustCoefficient, Term, shared_context


class ConstrainedDesign(eqx.Module):
    """Result of `optimise(system, variables=..., objective=..., constraints=...)`.

    **Fields:** `params` (names); `values` (SI), the design; `bounds`
    ((lo, hi) per variable); `objective`, the objective term's exact value
    there; `objective_name`; `constraints` (names); `constraint_values`
    (their terms' values, SI); `residuals` ($g_i$, relative, <= 0 where
    met; of the exact values); `multipliers` ($\\lambda_i$ of the scaled problem: 0 for inactive
    constraints; $\\lambda_i \\cdot$ `objective_scale` is $-\\partial f/\\partial g_i$
    in the objective's units); `objective_scale` (the objective's units per
    unit of scaled slope); `active` (bool per constraint: $g_i > -$`tol` for the smooth
    stand-in the solver enforced, e.g. a stress's KS aggregate, which lies
    slightly above the exact peak);
    `kkt` (the KKT residual); `tol`; `status`, a `jaxgear.DESIGN_STATUS`: `converged`,
    `"infeasible"` (a constraint is still violated when the penalty grew past
    1e6, or past `INFEASIBLE_PENALTY` = 1e3 at a stationary point of the
    violation — the projected gradient of $\\sum\\max(g_i, 0)^2$, normalised by
    its size, below `tol`; the least-violating design met is returned: least sum of
    squared relative violations), `"max_iterations"` (the evaluation budget
    spent), `"stalled"` (the line search failed in three outer iterations)
    or `"solve_failed"`; `message`; `evaluations`
    (forward-mode evaluations of every term), `solves` (load-sharing solves
    in them: one per evaluation when a term is dynamic, plus `n_samples`
    per `RobustCoefficient`);
    `history` (evaluations, variables + 2): every evaluated design's
    values, objective and largest residual; `choice`, the integer choices
    of this design (`(name, value)` pairs; empty without `choices=`);
    `candidates`, the other choices' designs.
    """

    params: tuple[str, ...] = eqx.field(static=True)
    values: np.ndarray
    bounds: tuple[tuple[float, float], ...] = eqx.field(static=True)
    objective: float
    objective_name: str = eqx.field(static=True)
    constraints: tuple[str, ...] = eqx.field(static=True)
    constraint_values: np.ndarray
    residuals: np.ndarray
    multipliers: np.ndarray
    objective_scale: float
    active: np.ndarray
    kkt: float
    tol: float
    status: DESIGN_STATUS = eqx.field(static=True)
    message: str = eqx.field(static=True)
    evaluations: int
    solves: int
    history: np.ndarray
    choice: tuple = eqx.field(static=True, default=())
    candidates: tuple = ()

    def summary(self) -> str:
        """The design, the objective and every constraint with its multiplier, as text."""
        rows = [f"status: {self.status} ({self.message}); KKT residual {self.kkt:.2e} (tol {self.tol:g})"]
        for p, v, (lo, hi) in zip(self.params, self.values, self.bounds):
            rows.append(f"  {p:<28} {v:.6g}   bounds [{lo:.6g}, {hi:.6g}]")
        rows.append(f"  objective: {self.objective_name} = {self.objective:.6g}")
        for name, val, g, lam, act in zip(
            self.constraints, self.constraint_values, self.residuals, self.multipliers, self.active
        ):
            flag = "active" if act else "inactive"
            rows.append(f"  {name:<44} value {val:.6g}  g = {g:+.2e}  lambda = {lam:.3g}  ({flag})")
        rows.append(f"  {self.evaluations} evaluations, {self.solves} load-sharing solves")
        return "\n".join(rows)


def _terms_of(objective, constraints):
    return (objective, *(c.term for c in constraints))


def _evaluate(system, x, params, terms, kwargs):
    # Exact values, smooth values, the status (successful unless a dynamic solve failed).
    s = replace_values(system, params, x)
    ls = load_sharing(s, **dict(kwargs)) if any(t.dynamic for t in terms) else None
    ctx = shared_context(s, terms, ls, kwargs)
    pairs = [t.value_and_smooth(s, ctx) for t in terms]
    exact = jnp.stack([jnp.asarray(v) for v, _ in pairs])
    smooth = jnp.stack([jnp.asarray(w) for _, w in pairs])
    status = STATUS.successful if ls is None else ls.status
    ok = (status == STATUS.successful) & jnp.all(jnp.isfinite(exact)) & jnp.all(jnp.isfinite(smooth))
    return smooth, (exact, ok)


@program  # one program per problem: every evaluation of every optimise call on it
def _value_and_jacobian(system, s, problem):
    params, lo, hi, terms, kwargs = problem
    lo, hi = jnp.asarray(lo), jnp.asarray(hi)

    def fun(s):
        return _evaluate(system, lo + (hi - lo) * s, params, terms, kwargs)

    def with_aux(s):
        smooth, aux = fun(s)
        return smooth, (smooth, aux)

    jac, (smooth, (exact, ok)) = jax.jacfwd(with_aux, has_aux=True)(s)
    return smooth, jac, exact, ok


def problem_of(system, variables, objective, constraints, **load_sharing_kwargs) -> tuple:
    """The static description of a design problem: `(params, lower, upper, terms, load_sharing keywords)`.

    Equal problems give equal tuples, so every evaluation of every `optimise`
    call on the same problem runs one compiled program.
    """
    params = tuple(variables)
    lo = tuple(float(variables[p][0]) for p in params)
    hi = tuple(float(variables[p][1]) for p in params)
    terms = _terms_of(objective, tuple(constraints))
    kwargs = dict(load_sharing_kwargs)
    if any(t.dynamic or isinstance(t, RobustCoefficient) for t in terms):
        kwargs = with_adjoint_in(kwargs, "forward", override=False)
        kwargs.setdefault("fundamental", fundamental_period(system))
    return params, lo, hi, terms, tuple(sorted(kwargs.items()))


@program  # several problems' designs in one vmapped call (pareto)
def _batched_value_and_jacobian(system, s, problem):
    return jax.vmap(lambda s: _value_and_jacobian(system, s, problem))(s)


def drive_batched(steps: list, system, problem, chunk_size: int) -> list:
    """Run several `al_steps` generators of one problem in lockstep, their pending designs in one vmapped call.

    Each round evaluates every generator's pending design, `chunk_size` rows per
    call (the last call padded with its last row: one compiled shape). Rows do
    not interact, so each result equals that generator's alone in the same chunk
    layout.
    """
    results: list = [None] * len(steps)
    pending = {}
    for i, g in enumerate(steps):
        try:
            pending[i] = next(g)
        except StopIteration as done:
            results[i] = done.value
    while pending:
        order = list(pending)
        rows = np.stack([pending[i] for i in order])
        out = []
        for lo in range(0, len(order), chunk_size):
            block = rows[lo : lo + chunk_size]
            pad = chunk_size - block.shape[0]
            if pad:
                block = np.concatenate([block, np.repeat(block[-1:], pad, axis=0)])
            smooth, jac, exact, ok = _batched_value_and_jacobian(system, jnp.asarray(block), problem)
            k = min(chunk_size, len(order) - lo)
            out += [
                (np.asarray(smooth)[j], np.asarray(jac)[j], np.asarray(exact)[j], bool(np.asarray(ok)[j]))
                for j in range(k)
            ]
        for i, raw in zip(order, out):
            try:
                pending[i] = steps[i].send(raw)
            except StopIteration as done:
                results[i] = done.value
                del pending[i]
    return results


def _check_variables(system, variables):
    if not isinstance(variables, Mapping) or not variables:
        raise ValueError(
            f"variables={variables!r} is invalid: it must be a non-empty mapping {{parameter: (lower, upper)}}."
        )
    params, _ = check_names(tuple(variables), ())
    bounds = []
    for p in params:
        b = variables[p]
        if len(b) != 2:
            raise ValueError(f"variables[{p!r}]={b!r} is invalid: it must be a (lower, upper) pair (SI).")
        lo, hi = float(b[0]), float(b[1])
        check_value(p, lo)
        check_value(p, hi)
        if not hi > lo:
            raise ValueError(
                f"variables[{p!r}]=({lo!r}, {hi!r}) is invalid: the upper bound must exceed the lower."
            )
        bounds.append((lo, hi))
    return params, tuple(bounds)


def optimise_design(
    system: PlanetarySystem,
    variables: Mapping[str, tuple[float, float]],
    objective: Term,
    constraints: Sequence[Limit] = (),
    *,
    initial: Mapping[str, float] | None = None,
    tol: float = 1e-4,
    max_evaluations: int = 120,
    penalty: float = 10.0,
    choices: Mapping[str, Sequence[int]] | None = None,
    starts: int = 1,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> ConstrainedDesign:
    """Minimise a design term over several named parameters within bounds, subject to `Limit`s.

    **Arguments:**

    - `system`: the base design.
    - `variables`: `{parameter: (lower, upper)}` (names of `jaxgear.PARAMETERS`, SI).
    - `objective`: a design term (`jaxgear.Coefficient`, `SleeveMass`, ...).
    - `constraints`: `jaxgear.Limit`s on terms.
    - `initial`: start values (default the system's values, clipped into the bounds).
    - `tol`: KKT tolerance of the scaled problem (module docstring).
    - `max_evaluations`: evaluations allowed (each one solve when a term is dynamic).
    - `penalty`: the first $\\mu$.
    - `choices`: integer design choices solved by enumeration around the
      continuous solve, e.g. `{"n_bolts": (16, 24, 32)}` (`CHOICES`: the
      integers of the stage that leave every array's shape as it is): the
      continuous problem is solved for each combination and the best
      converged design returned, the others in its `candidates`.
    - `starts`: solves from `starts` start points (the given one, then Halton
      points of the box), run in lockstep with one vmapped evaluation per
      round; the best converged design is returned, the others in its
      `candidates` (the terms need not be convex: a coefficient over sleeve
      thickness is not, docs/validation.md M).
    - other keywords go to `load_sharing` (`method=jaxgear.Periodic(steps_per_period=64)`, ...).

    **Returns:** a `ConstrainedDesign`.

    **Raises:** `ValueError` naming a bad variable, bound, term, limit, choice or start value.
    """
    load_sharing_kwargs = solve_keywords(method, periods, rigid_ring)
    if choices:
        return _enumerate(
            system,
            variables,
            objective,
            constraints,
            choices,
            initial,
            tol,
            max_evaluations,
            penalty,
            starts,
            load_sharing_kwargs,
        )
    if int(starts) < 1:
        raise ValueError(f"starts={starts!r} is invalid: it must be >= 1.")
    steps, problem = design_steps(
        system, variables, objective, constraints, initial, tol, max_evaluations, penalty, load_sharing_kwargs
    )
    if int(starts) == 1:

        def evaluate_raw(s):
            smooth, jac, exact, ok = _value_and_jacobian(system, jnp.asarray(s), problem)
            return np.asarray(smooth), np.asarray(jac), np.asarray(exact), bool(ok)

        return drive(steps, evaluate_raw)
    # Several starts: the given one and Halton points of the box, solved in lockstep.
    bounds, _ = start_of(system, variables, initial, tol, max_evaluations)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    others = [
        al_steps(
            problem,
            tuple(constraints),
            objective,
            lo + (hi - lo) * u,
            bounds,
            float(tol),
            int(max_evaluations),
            float(penalty),
        )
        for u in halton(int(starts) - 1, len(bounds))
    ]
    runs = drive_batched([steps, *others], system, problem, int(starts))
    return best_of(runs)


def halton(n: int, dim: int) -> np.ndarray:
    """The first `n` points (n, dim) of the Halton sequence in [0, 1)^dim (bases: the first `dim` primes; index from 1).

    `scipy.stats.qmc.Halton`, unscrambled, past its first point (the origin).
    """
    engine = qmc.Halton(int(dim), scramble=False)
    engine.fast_forward(1)
    return engine.random(int(n))


def best_of(runs) -> "ConstrainedDesign":
    """The best of several solves of one problem: the converged one with the least objective, else the
    least-violating; the others in its `candidates`."""
    converged = [r for r in runs if r.status == DESIGN_STATUS.converged]
    if converged:
        best = min(converged, key=lambda r: r.objective)
    else:
        best = min(runs, key=lambda r: float(np.sum(np.maximum(r.residuals, 0.0) ** 2)))
    return dataclasses.replace(best, candidates=tuple(r for r in runs if r is not best))


def design_steps(system, variables, objective, constraints, initial, tol, max_evaluations, penalty, kwargs):
    """The checked problem's `al_steps` generator and its static `problem` tuple (ValueError for bad input)."""
    bounds, x0 = start_of(system, variables, initial, tol, max_evaluations)
    objective, constraints = check_terms(objective, constraints)
    problem = problem_of(system, dict(zip(tuple(variables), bounds)), objective, constraints, **kwargs)
    steps = al_steps(
        problem, constraints, objective, x0, bounds, float(tol), int(max_evaluations), float(penalty)
    )
    return steps, problem


def check_terms(objective, constraints) -> tuple[Term, tuple[Limit, ...]]:
    """The objective and the constraints, checked (ValueError naming a bad one)."""
    if not isinstance(objective, Term):
        raise ValueError(f"objective={objective!r} is invalid: it must be a jaxgear design term.")
    constraints = tuple(constraints)
    for c in constraints:
        if not isinstance(c, Limit):
            raise ValueError(f"constraints: {c!r} is invalid: each must be a jaxgear.Limit.")
    return objective, constraints


def start_of(system, variables, initial, tol, max_evaluations):
    """`(bounds, x0)`: the checked variables' bounds and start values (ValueError naming a bad one)."""
    params, bounds = _check_variables(system, variables)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol={tol!r} is invalid: it must be finite and > 0.")
    if int(max_evaluations) < 1:
        raise ValueError(f"max_evaluations={max_evaluations!r} is invalid: it must be >= 1.")
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    x0 = np.array(
        [
            float(np.clip(np.asarray(get_parameter(system, p)), lo[i], hi[i]))
            if initial is None or p not in initial
            else float(initial[p])
            for i, p in enumerate(params)
        ]
    )
    for i, p in enumerate(params):
        if not lo[i] <= x0[i] <= hi[i]:
            raise ValueError(f"initial[{p!r}]={x0[i]!r} is invalid: it must lie within {bounds[i]!r}.")
    return bounds, x0


#: The integer design choices `optimise(..., choices=)` enumerates.
CHOICES = ("n_bolts",)


def with_choice(system: PlanetarySystem, name: str, value: int) -> PlanetarySystem:
    """`system` with the integer design choice `name` (one of `CHOICES`) set to `value` (checked)."""
    if name not in CHOICES:
        raise ValueError(f"choices: {name!r} is invalid: it must be one of {list(CHOICES)}.")
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"choices[{name!r}]: {value!r} is invalid: it must be an integer.")
    structure = dataclasses.replace(system.ring_structure, n_bolts=int(value))
    return eqx.tree_at(lambda s: s.ring_structure, system, structure)


def _enumerate(
    system, variables, objective, constraints, choices, initial, tol, max_evaluations, penalty, starts, kw
):
    names = tuple(choices)
    runs = []
    for combo in itertools.product(*(tuple(choices[n]) for n in names)):
        s = system
        for name, value in zip(names, combo):
            s = with_choice(s, name, value)
        r = optimise_design(
            s,
            variables,
            objective,
            constraints,
            initial=initial,
            tol=tol,
            max_evaluations=max_evaluations,
            penalty=penalty,
            starts=starts,
            **kw,
        )
        runs.append(dataclasses.replace(r, choice=tuple(zip(names, combo))))
    return best_of(runs)


_LBFGS = optax.scale_by_lbfgs()
#: optax's L-BFGS directions (`scale_by_lbfgs`, memory 10), compiled once per number of
#: variables (here and in `calibrate`): called eagerly, the update's two-loop recursion (a
#: scan) was traced and lowered again at every step (about 0.1 s a step).
lbfgs_init = program(_LBFGS.init)
lbfgs_update = program(_LBFGS.update)


def drive(steps, evaluate_raw):
    """Run one `al_steps` generator, evaluating each design it asks for with `evaluate_raw`."""
    try:
        request = next(steps)
        while True:
            request = steps.send(evaluate_raw(request))
    except StopIteration as done:
        return done.value


def al_steps(
    problem, constraints, objective, x0, bounds, tol, max_evals, mu, objective_index=0, indices=None
):
    # The augmented-Lagrangian iteration as a generator: it yields every scaled design s it
    # needs evaluated and is sent back `(smooth, jacobian, exact, ok)` (numpy), so that one
    # driver can evaluate one problem and another several problems' requests in one batch.
    # objective_index: the objective's row among the problem's terms; indices: each
    # constraint's row (default: the rows after the objective's, in order).
    params, lo, hi = problem[0], np.array(problem[1]), np.array(problem[2])
    n, m = len(params), len(constraints)
    # Load-sharing solves per evaluation: one for the dynamic terms, n_samples per robust term.
    dynamic = int(any(t.dynamic for t in problem[3])) + sum(
        t.n_samples for t in problem[3] if isinstance(t, RobustCoefficient)
    )
    oi = int(objective_index)
    rows = list(range(1, m + 1)) if indices is None else [int(i) for i in indices]
    cache: dict[bytes, tuple] = {}
    history = []

    def evaluate(s):
        key = np.asarray(s, dtype=np.float64).tobytes()
        if key not in cache:
            smooth, jac, exact, ok = yield np.asarray(s, dtype=np.float64)
            g = np.array([c.residual(smooth[r]) for r, c in zip(rows, constraints)])
            dg = np.array([_residual_gradient(c, jac[r]) for r, c in zip(rows, constraints)])
            g_exact = np.array([c.residual(exact[r]) for r, c in zip(rows, constraints)])
            picked = np.concatenate([[exact[oi]], exact[rows]])  # objective, then the constraints' terms
            cache[key] = (smooth[oi], jac[oi], g.reshape(m), dg.reshape(m, n), picked, g_exact.reshape(m), ok)
            history.append([*(lo + (hi - lo) * np.asarray(s)), exact[oi], max(g_exact.max(initial=0.0), 0.0)])
        return cache[key]

    def finish(s, lam, scale, residual, status, message):
        ev = yield from evaluate(s)
        return _result(
            problem,
            constraints,
            objective,
            s,
            ev,
            lam,
            scale,
            residual,
            tol,
            bounds,
            status,
            message,
            len(cache),
            dynamic,
            history,
        )

    s = np.clip((x0 - lo) / (hi - lo), 0.01, 0.99)  # at a bound sin's slope is 0: start inside
    v = np.arcsin(np.clip(2 * s - 1, -1.0, 1.0))
    f0, df0, *_rest, ok = yield from evaluate(s)
    if not ok:
        return (
            yield from finish(
                s, np.zeros(m), 1.0, np.inf, DESIGN_STATUS.solve_failed, "the first design's solve failed"
            )
        )
    scale = max(float(np.max(np.abs(df0))), 1e-12 * max(abs(float(f0)), 1.0))
    lam = np.zeros(m)
    best = None  # feasible designs by objective, then infeasible ones by violation
    prev_violation = np.inf
    omega = 1e-2  # the first inner tolerance
    stalls = 0
    infeasible_point = False
    status, message = DESIGN_STATUS.max_iterations, f"stopped after {max_evals} evaluations"

    def s_of(v):
        return 0.5 * (1.0 + np.sin(v))

    def lagrangian(v, lam, mu):
        f, df, g, dg, _, _, ok = yield from evaluate(s_of(v))
        if not ok:
            return np.inf, np.zeros_like(v)
        shifted = np.maximum(0.0, lam + mu * g)
        value = f / scale + np.sum(shifted**2 - lam**2) / (2 * mu)
        grad_s = df / scale + shifted @ dg
        return value, grad_s * 0.5 * np.cos(v)

    def kkt(s, lam):
        _, df, g, dg, *_ = yield from evaluate(s)
        grad = df / scale + lam @ dg
        stat = np.max(np.abs(np.clip(s - grad, 0.0, 1.0) - s))
        feas = float(np.max(np.maximum(g, 0.0), initial=0.0))
        comp = float(np.max(np.abs(lam * g), initial=0.0))
        return max(stat, feas, comp), feas

    while len(cache) < max_evals:
        # Inner: minimise L_A over v with L-BFGS directions and an Armijo backtracking search.
        state = lbfgs_init(jnp.asarray(v))
        value, grad = yield from lagrangian(v, lam, mu)
        fresh = True  # no curvature pairs yet: the direction is the bare gradient
        for _ in range(50):
            s = s_of(v)
            _, df, g, dg, *_ = yield from evaluate(s)
            shifted = np.maximum(0.0, lam + mu * g)
            grad_s = df / scale + shifted @ dg
            if np.max(np.abs(np.clip(s - grad_s, 0.0, 1.0) - s)) <= omega or len(cache) >= max_evals:
                break
            direction, state = lbfgs_update(jnp.asarray(grad), state, jnp.asarray(v))
            direction = -np.asarray(direction)  # scale_by_lbfgs returns H g; the step is -H g
            slope = float(grad @ direction)
            if slope >= 0:  # not a descent direction: restart the memory on the gradient
                state = lbfgs_init(jnp.asarray(v))
                direction, slope = -grad, -float(grad @ grad)
                fresh = True
            # The least decrease a comparison of two evaluations can resolve: the inner
            # minimum is reached where even a full step predicts less (halving the step
            # would only compare rounding).
            resolution = LINE_SEARCH_RESOLUTION * max(abs(float(value)), 1.0)
            if -slope <= resolution:
                break
            # A bare gradient has no length scale: its first trial moves v by at most 0.25 rad.
            step = min(1.0, 0.25 / max(float(np.max(np.abs(direction))), 1e-300)) if fresh else 1.0
            fresh = False
            accepted = unresolved = False
            trial, t_value, t_grad = v, value, grad
            while len(cache) < max_evals:
                trial = v + step * direction
                t_value, t_grad = yield from lagrangian(trial, lam, mu)
                if t_value <= value + 1e-4 * step * slope:
                    accepted = True
                    break
                step *= 0.5
                unresolved = -step * slope <= resolution
                if step < 1e-8 or unresolved:
                    break
            if not accepted:
                stalls += 0 if unresolved else 1  # at the rounding: the inner minimum, not a failure
                break
            v, value, grad = trial, t_value, t_grad
        s = s_of(v)
        f, _, g, _, exact, _, ok = yield from evaluate(s)
        violation = float(np.max(np.maximum(g, 0.0), initial=0.0))
        lam = np.maximum(0.0, lam + mu * g)
        # Feasible designs by objective, then infeasible ones by their summed squared violation
        # (what the augmented Lagrangian minimises as mu grows).
        squares = float(np.sum(np.maximum(g, 0.0) ** 2))
        key = (0, float(exact[0])) if violation <= tol else (1, squares)
        if best is None or key < best[0]:
            best = (key, s.copy(), lam.copy())
        residual, _ = yield from kkt(s, lam)
        if residual <= tol:
            status, message = DESIGN_STATUS.converged, f"KKT residual {residual:.2e} <= {tol:g}"
            best = (key, s.copy(), lam.copy())
            break
        if violation > tol and mu >= INFEASIBLE_PENALTY:
            # A stationary point of the violation (the projected gradient of sum max(g, 0)^2,
            # normalised by the violation's size, vanishes): no nearby design violates less.
            _, _, g_b, dg_b, *_ = yield from evaluate(best[1])
            excess = np.maximum(g_b, 0.0)
            if np.any(excess > 0):
                direction = (excess @ dg_b) / np.sqrt(np.sum(excess**2))
                moved = np.max(np.abs(np.clip(best[1] - direction, 0.0, 1.0) - best[1]))
                if moved <= tol:
                    infeasible_point = True
                    break
        if violation > 0.25 * prev_violation:
            mu *= 10.0
        prev_violation = violation
        omega = max(0.1 * omega, 0.1 * tol)
        if mu > 1e8:
            break
        if stalls >= 3:  # the line search failed in three outer iterations: a non-smooth point?
            status = DESIGN_STATUS.stalled
            message = "the line search failed three times (a non-smooth term at the design?)"
            break
    assert best is not None
    _, s, lam = best
    residual, feas = yield from kkt(s, lam)
    if status != DESIGN_STATUS.converged and feas > tol and (mu >= 1e6 or infeasible_point):
        *_, g_exact, _ = yield from evaluate(s)
        worst = int(np.argmax(g_exact))
        status = DESIGN_STATUS.infeasible
        message = (
            f"no design within the bounds meets {constraints[worst].name}: the least-violating design met "
            f"(least summed squared relative violation) misses it by {100 * g_exact[worst]:.3g} % (returned)"
        )
    return (yield from finish(s, lam, scale, residual, status, message))


INFEASIBLE_PENALTY = 1e3  # from this penalty on, a stationary point of the violation ends the search

# The line search's resolution, relative to the augmented Lagrangian's value: it stops where
# a step predicts less decrease than this (about 4500 float64 rounding units). The 1-D dynamic
# design (tests/test_constrained.py) ended its inner loop at a value of 264 whose trials 1e-12 m
# apart differed by up to 2.4e-11 (9e-14 relative) against a predicted decrease of 1e-12: the
# search halved its step 27 times, one load-sharing solve each, on rounding alone.
LINE_SEARCH_RESOLUTION = 1e-12


def _residual_gradient(limit: Limit, grad):
    if limit.upper is not None:
        return grad / limit.upper
    assert limit.lower is not None
    return -grad / limit.lower


def _result(
    problem,
    constraints,
    objective,
    s,
    ev,
    lam,
    scale,
    residual,
    tol,
    bounds,
    status,
    message,
    evals,
    dynamic,
    history,
):
    params, lo, hi = problem[0], np.array(problem[1]), np.array(problem[2])
    _, _, g_smooth, _, exact, g_exact, _ = ev
    active = g_smooth > -tol  # the constraint as the solver enforced it (the smooth stand-in)
    return ConstrainedDesign(
        params,
        lo + (hi - lo) * np.asarray(s),
        bounds,
        float(exact[0]),
        objective.name,
        tuple(c.name for c in constraints),
        np.asarray(exact[1:]),
        np.asarray(g_exact),
        lam,
        float(scale),
        active,
        float(residual),
        tol,
        status,
        message,
        evals,
        evals * dynamic,
        np.array(history),
    )
