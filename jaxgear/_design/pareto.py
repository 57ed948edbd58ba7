"""The trade-off between two design terms: a Pareto front by ε-constraint solves, batched.

For objectives $(a, b)$, the front is traced as
$\\min a$ s.t. the problem's constraints and $b \\le \\varepsilon_k$
(Haimes, Lasdon & Wismer, "On a bicriterion formulation of the problems of
integrated system identification and system optimization", IEEE Trans. SMC
1(3), 1971): the two anchors ($\\min a$ and $\\min b$ alone) fix the range of
$b$, and the $\\varepsilon_k$ are spread evenly between them (or given). Each
point is one augmented-Lagrangian solve (`lagrangian.py`), all of them run
in lockstep with their pending designs evaluated in one `jax.vmap`ped call
per round (chunks of `chunk_size`), so a front costs about as many rounds as
its slowest point needs. A point that fails (infeasible $\\varepsilon$, a
failed solve) keeps its status and message; the others are what they would
be without it.
"""

from collections.abc import Mapping, Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._analysis.coefficients import load_sharing
from .._core.status import DESIGN_STATUS, status_name
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, SolveOptions, solve_options
from .._system.registry import replace_values
from .._system.system import PlanetarySystem
from .constrained import (
    best_of,
    check_terms,
    drive_batched,
    halton,
    problem_of,
    start_of,
)
from .lagrangian import al_steps
from .result import DesignResult
from .terms import Context, Limit, Term


class ParetoFront(eqx.Module):
    """Result of `pareto`: one row per point, the two anchors first.

    **Fields:** `objectives` (the two terms' names); `params`; `values`
    (points, variables), SI; `first`, `second` (points,), the two terms'
    exact values (their units); `epsilon` (points,), the bound put on the
    second term (NaN for the anchors); `status`, `messages` (per point, as
    `DesignResult`); `designs`, every point's `DesignResult`;
    `evaluations` (every solve's: all the anchors' starts, their restarts and the
    interior points), `rounds` (batched calls' rounds); `restarts`, the anchors
    solved again from the other anchor's design because it beat them in their own
    term (a local minimum; 0, 1 or 2).
    """

    objectives: tuple[str, str] = eqx.field(static=True)
    params: tuple[str, ...] = eqx.field(static=True)
    values: np.ndarray
    first: np.ndarray
    second: np.ndarray
    epsilon: np.ndarray
    status: tuple[DESIGN_STATUS, ...]
    messages: tuple[str, ...] = eqx.field(static=True)
    designs: tuple[DesignResult, ...]
    evaluations: int
    rounds: int
    restarts: int = 0

    @property
    def ok(self) -> np.ndarray:
        """True for the points whose solve converged."""
        return np.array([bool(s == DESIGN_STATUS.converged) for s in self.status])

    @property
    def dominated(self) -> np.ndarray:
        """True for the converged points that another converged point dominates (no worse in
        both terms and better in one, each beyond a relative 1e-4, the solves' default KKT
        tolerance): not on the front. The terms need not be convex, so a solve can stop at a
        local minimum that another point of the front beats (`examples/sleeve_design.py`)."""
        ok, a, b = self.ok, np.asarray(self.first), np.asarray(self.second)
        tol_a, tol_b = 1e-4 * np.abs(a), 1e-4 * np.abs(b)
        out = np.zeros(a.shape, dtype=bool)
        for i in np.flatnonzero(ok):
            no_worse = ok & (a <= a[i] + tol_a[i]) & (b <= b[i] + tol_b[i])
            better = (a < a[i] - tol_a[i]) | (b < b[i] - tol_b[i])
            out[i] = bool(np.any(no_worse & better))
        return out

    def format(self) -> str:
        """A text table of the front."""
        a, b = self.objectives
        rows = [f"{'':>3} {a:>24} {b:>24} {'epsilon':>12}  " + " ".join(f"{p:>18}" for p in self.params)]
        for i in range(self.values.shape[0]):
            vals = " ".join(f"{v:18.6g}" for v in self.values[i])
            note = "" if self.ok[i] else f"  {status_name(self.status[i])}: {self.messages[i]}"
            if self.dominated[i]:
                note += "  dominated"
            rows.append(
                f"{i:>3} {self.first[i]:24.6g} {self.second[i]:24.6g} {self.epsilon[i]:12.5g}  {vals}{note}"
            )
        return "\n".join(rows)


def pareto(
    system: PlanetarySystem,
    objectives: tuple[Term, Term],
    variables: Mapping[str, tuple[float, float]],
    constraints: Sequence[Limit] = (),
    *,
    points: int = 8,
    epsilons: Sequence[float] | None = None,
    chunk_size: int = 8,
    tol: float = 1e-4,
    max_evaluations: int = 120,
    penalty: float = 10.0,
    starts: int = 1,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> ParetoFront:
    """The Pareto front of two design terms over `variables`, subject to `constraints` (ε-constraint).

    **Arguments:**

    - `objectives`: `(a, b)`, two design terms, both minimised.
    - `variables`, `constraints`, `tol`, `max_evaluations`, `penalty`: as `optimise`.
    - `points`: points on the front, the two anchors included (>= 3).
    - `epsilons`: the bounds on `b` for the interior points (default
      `points - 2` spread evenly between the anchors' values of `b`).
    - `chunk_size`: designs per batched call.
    - `starts`: start points of each anchor's solve (as `optimise`); each
      interior point starts on the segment between the anchors' designs. An
      anchor whose term the other anchor's design beats (a local minimum) is
      solved once more from that design (`ParetoFront.restarts`).
    - other keywords go to `load_sharing`.

    **Returns:** a `ParetoFront` (anchors first: $\\min a$, then $\\min b$).

    **Raises:** `ValueError` naming a bad objective, variable, constraint, `points` or `epsilons`.
    """
    options = solve_options(method, periods, rigid_ring, system)
    if not (isinstance(objectives, (tuple, list)) and len(objectives) == 2):
        raise ValueError(f"objectives={objectives!r} is invalid: it must be a pair of design terms (a, b).")
    a, b = objectives
    for name, t in (("objectives[0]", a), ("objectives[1]", b)):
        if not isinstance(t, Term):
            raise ValueError(f"{name}={t!r} is invalid: it must be a jaxgear design term.")
    if int(points) < 3:
        raise ValueError(
            f"points={points!r} is invalid: it must be >= 3 (two anchors and one interior point)."
        )
    if int(chunk_size) < 1:
        raise ValueError(f"chunk_size={chunk_size!r} is invalid: it must be >= 1.")
    if int(starts) < 1:
        raise ValueError(f"starts={starts!r} is invalid: it must be >= 1.")
    if epsilons is not None:
        eps = np.atleast_1d(np.asarray(epsilons, dtype=np.float64))
        if eps.ndim != 1 or eps.size == 0 or not np.all(np.isfinite(eps)) or np.any(eps == 0):
            raise ValueError(
                f"epsilons={epsilons!r} is invalid: it must be a non-empty 1-D sequence of finite, non-zero values."
            )
    _, constraints = check_terms(a, constraints)
    n_c = len(constraints)
    bounds, x0 = start_of(system, variables, None, tol, max_evaluations)
    # Every point's problem has the terms (a, the constraints' terms..., b): one compiled
    # program; each point picks its objective's row and its constraints' rows.
    problem = problem_of(
        system,
        dict(zip(tuple(variables), bounds)),
        a,
        (*constraints, Limit(b, upper=1.0)),
        options,
    )
    rows = list(range(1, n_c + 1))

    def steps(objective, index, limits, extra_rows, start):
        return al_steps(
            problem,
            (*constraints, *limits),
            objective,
            start,
            bounds,
            float(tol),
            int(max_evaluations),
            float(penalty),
            index,
            rows + extra_rows,
        )

    # The anchors from `starts` start points each (the system's design, then Halton points).
    lo, hi = np.array([q[0] for q in bounds]), np.array([q[1] for q in bounds])
    firsts = [x0, *(lo + (hi - lo) * u for u in halton(int(starts) - 1, len(bounds)))]
    anchor_steps = [steps(a, 0, (), [], x) for x in firsts] + [steps(b, n_c + 1, (), [], x) for x in firsts]
    anchors, rounds_a = drive_counted(anchor_steps, system, problem, chunk_size)
    ra, rb = best_of(anchors[: len(firsts)]), best_of(anchors[len(firsts) :])
    b_of_a = _term_value(ra, system, b, problem[4])
    a_of_b = _term_value(rb, system, a, problem[4])
    # An anchor that the other anchor's design beats in its own term stopped at a local
    # minimum (the terms need not be convex): it is solved again from that design, and the
    # better of its solves kept (`ParetoFront.restarts`).
    again = []
    if _beats(rb, b_of_a, ra):
        again.append(("b", steps(b, n_c + 1, (), [], ra.values)))
    if _beats(ra, a_of_b, rb):
        again.append(("a", steps(a, 0, (), [], rb.values)))
    redone, rounds_r = [], 0
    if again:
        redone, rounds_r = drive_counted([g for _, g in again], system, problem, chunk_size)
        for (which, _), new in zip(again, redone):
            if which == "b":
                rb = best_of([rb, *rb.candidates, new])
                a_of_b = _term_value(rb, system, a, problem[4])
            else:
                ra = best_of([ra, *ra.candidates, new])
                b_of_a = _term_value(ra, system, b, problem[4])
    if epsilons is None:
        eps = np.linspace(float(rb.objective), b_of_a, int(points))[1:-1]
    # Each interior point starts on the segment between the anchors' designs, by its bound.
    width = b_of_a - float(rb.objective)
    fractions = np.clip((eps - float(rb.objective)) / width, 0.0, 1.0) if width != 0 else np.zeros(eps.size)
    interior_steps = [
        steps(a, 0, (Limit(b, upper=float(e)),), [n_c + 1], rb.values + f * (ra.values - rb.values))
        for e, f in zip(eps, fractions)
    ]
    interior, rounds_i = drive_counted(interior_steps, system, problem, chunk_size)
    designs = (ra, rb, *interior)
    first = np.array([float(ra.objective), a_of_b] + [float(d.objective) for d in interior])
    second = np.array([b_of_a, float(rb.objective)] + [float(d.constraint_values[n_c]) for d in interior])
    return ParetoFront(
        (a.name, b.name),
        ra.params,
        np.stack([d.values for d in designs]),
        first,
        second,
        np.concatenate([[np.nan, np.nan], eps]),
        tuple(d.status for d in designs),
        tuple(d.message for d in designs),
        designs,
        int(sum(r.evaluations for r in (*anchors, *redone, *interior))),
        rounds_a + rounds_r + rounds_i,
        len(again),
    )


def _beats(anchor: DesignResult, other_value: float, other: DesignResult) -> bool:
    # The other converged anchor's design is lower in this anchor's own term, beyond the
    # relative 1e-4 of `ParetoFront.dominated`.
    if not (anchor.converged and other.converged):
        return False
    own = float(anchor.objective)
    return other_value < own - 1e-4 * abs(own)


def _term_value(design: DesignResult, system, term: Term, options: SolveOptions) -> float:
    # A term's exact value at a design (one evaluation; a dynamic term solves the stage).
    s = replace_values(system, design.params, jnp.asarray(design.values))
    ls = load_sharing(s, **options.keywords()) if term.dynamic else None
    return float(term.value(s, Context(ls, options)))


def drive_counted(steps, system, problem, chunk_size):
    """`drive_batched` of `steps` (one problem), and the number of rounds it took."""
    counter = _Rounds(steps)
    return drive_batched(counter.wrapped, system, problem, int(chunk_size)), counter.rounds


class _Rounds:
    # Counts the rounds of a lockstep drive: the most requests of any one generator.
    def __init__(self, steps):
        self.counts = [0] * len(steps)
        self.wrapped = [self._wrap(i, g) for i, g in enumerate(steps)]

    def _wrap(self, i, g):
        try:
            request = next(g)
            while True:
                self.counts[i] += 1
                raw = yield request
                request = g.send(raw)
        except StopIteration as done:
            return done.value

    @property
    def rounds(self) -> int:
        return max(self.counts, default=0)
