"""The augmented-Lagrangian iteration of a constrained design (Nocedal & Wright 2006, ch. 17),
its inner minimisations by optax's L-BFGS directions with a backtracking line search, as a
generator that asks for each design's evaluation (`drive`, `drive_batched` run it)."""

import jax.numpy as jnp
import numpy as np
import optax

from .._core.program import program
from .._core.status import DESIGN_STATUS
from .result import DesignResult
from .terms import Limit, RobustCoefficient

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
        return design_result(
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
    # d g / d value of `Limit.residual`: 1/|u| for an upper limit, -1/|l| for a lower one.
    if limit.upper is not None:
        return grad / abs(limit.upper)
    assert limit.lower is not None
    return -grad / abs(limit.lower)


def design_result(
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
    return DesignResult(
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
