"""`optimise`: the one design optimiser, an augmented Lagrangian around optax's L-BFGS.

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
import functools
import itertools
from collections.abc import Mapping, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.stats import qmc

from .._analysis.coefficients import load_sharing
from .._analysis.evaluate import check_names
from .._core.program import program
from .._core.status import DESIGN_STATUS, STATUS
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, SolveOptions, solve_options
from .._system.ranges import sleeve_range
from .._system.registry import check_value, get_parameter, replace_values
from .._system.system import PlanetarySystem
from .lagrangian import al_steps, drive
from .result import DesignResult
from .terms import Coefficient, Limit, RobustCoefficient, Term, shared_context


def _terms_of(objective, constraints):
    return (objective, *(c.term for c in constraints))


def _evaluate(system, x, params, terms, options):
    # Exact values, smooth values, the status (successful unless a dynamic solve failed).
    s = replace_values(system, params, x)
    ls = load_sharing(s, **options.keywords()) if any(t.dynamic for t in terms) else None
    ctx = shared_context(s, terms, ls, options)
    pairs = [t.value_and_smooth(s, ctx) for t in terms]
    exact = jnp.stack([jnp.asarray(v) for v, _ in pairs])
    smooth = jnp.stack([jnp.asarray(w) for _, w in pairs])
    status = STATUS.successful if ls is None else ls.status
    ok = (status == STATUS.successful) & jnp.all(jnp.isfinite(exact)) & jnp.all(jnp.isfinite(smooth))
    return smooth, (exact, ok)


@program  # one program per problem: every evaluation of every optimise call on it
def _value_and_jacobian(system, s, problem):
    params, lo, hi, terms, options = problem
    lo, hi = jnp.asarray(lo), jnp.asarray(hi)

    def fun(s):
        return _evaluate(system, lo + (hi - lo) * s, params, terms, options)

    def with_aux(s):
        smooth, aux = fun(s)
        return smooth, (smooth, aux)

    jac, (smooth, (exact, ok)) = jax.jacfwd(with_aux, has_aux=True)(s)
    return smooth, jac, exact, ok


def problem_of(system, variables, objective, constraints, options: SolveOptions) -> tuple:
    """The static description of a design problem: `(params, lower, upper, terms, SolveOptions)`.

    Equal problems give equal tuples, so every evaluation of every `optimise`
    call on the same problem runs one compiled program.
    """
    params = tuple(variables)
    lo = tuple(float(variables[p][0]) for p in params)
    hi = tuple(float(variables[p][1]) for p in params)
    terms = _terms_of(objective, tuple(constraints))
    if any(t.dynamic or isinstance(t, RobustCoefficient) for t in terms):
        options = options.with_adjoint("forward", override=False).with_fundamental(system)
    return params, lo, hi, terms, options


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


def optimise(
    system: PlanetarySystem,
    variables: Mapping[str, tuple[float, float]] | None = None,
    objective: Term | None = None,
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
) -> DesignResult:
    """Minimise a design term over named parameters within bounds, subject to `Limit`s.

    **Arguments:**

    - `system`: the base design.
    - `variables`: `{parameter: (lower, upper)}` (names of `jaxgear.PARAMETERS`, SI);
      default the sleeve thickness over the stage's range (the paper's 3-18 mm up to the
      rim thickness, `jaxgear/_system/ranges.py`).
    - `objective`: a design term (`jaxgear.Coefficient`, `SleeveMass`, ...); default
      `jaxgear.Coefficient("internal")`, the internal max-based load-sharing coefficient.
    - `constraints`: `jaxgear.Limit`s on terms, e.g. the most flexible sleeve whose
      ring–planet mesh stiffness stays above $k_{min}$:
      `jg.optimise(system, constraints=[jg.Limit(jg.RingMeshStiffness(), lower=k_min)])`.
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
    - `method`, `periods`, `rigid_ring`: how the dynamic terms' load sharing is solved
      (as `jaxgear.load_sharing`; differentiated in forward mode unless `method` names
      its own adjoint).

    **Returns:** a `DesignResult`; its `status` says whether it converged.

    **Raises:** `ValueError` naming a bad variable, bound, term, limit, choice or start value.
    """
    if variables is None:
        variables = {"sleeve_thickness": sleeve_range(system)}
    if objective is None:
        objective = Coefficient("internal")
    options = solve_options(method, periods, rigid_ring, system)
    if choices:
        # Each combination of the integer choices solved as its own continuous problem.
        solve = functools.partial(
            optimise,
            variables=variables,
            objective=objective,
            constraints=constraints,
            initial=initial,
            tol=tol,
            max_evaluations=max_evaluations,
            penalty=penalty,
            starts=starts,
            method=options.method,
            periods=options.periods,
            rigid_ring=options.rigid_ring,
        )
        return _enumerate(system, choices, solve)
    if int(starts) < 1:
        raise ValueError(f"starts={starts!r} is invalid: it must be >= 1.")
    steps, problem = design_steps(
        system, variables, objective, constraints, initial, tol, max_evaluations, penalty, options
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


def best_of(runs) -> "DesignResult":
    """The best of several solves of one problem: the converged one with the least objective, else the
    least-violating; the others in its `candidates`."""
    converged = [r for r in runs if r.status == DESIGN_STATUS.converged]
    if converged:
        best = min(converged, key=lambda r: r.objective)
    else:
        best = min(runs, key=lambda r: float(np.sum(np.maximum(r.residuals, 0.0) ** 2)))
    return dataclasses.replace(best, candidates=tuple(r for r in runs if r is not best))


def design_steps(system, variables, objective, constraints, initial, tol, max_evaluations, penalty, options):
    """The checked problem's `al_steps` generator and its static `problem` tuple (ValueError for bad input)."""
    bounds, x0 = start_of(system, variables, initial, tol, max_evaluations)
    objective, constraints = check_terms(objective, constraints)
    problem = problem_of(system, dict(zip(tuple(variables), bounds)), objective, constraints, options)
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
            raise ValueError(f"initial[{p!r}]={float(x0[i])!r} is invalid: it must lie within {bounds[i]!r}.")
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


def _enumerate(system, choices, solve):
    # `solve(system)` for every combination of the integer `choices`; the best kept.
    names = tuple(choices)
    runs = []
    for combo in itertools.product(*(tuple(choices[n]) for n in names)):
        s = system
        for name, value in zip(names, combo):
            s = with_choice(s, name, value)
        r = solve(s)
        runs.append(dataclasses.replace(r, choice=tuple(zip(names, combo))))
    return best_of(runs)
