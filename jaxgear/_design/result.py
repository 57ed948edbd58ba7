"""`DesignResult`: what `optimise` returns."""

import equinox as eqx
import numpy as np

from .._core.status import DESIGN_STATUS, status_name


class DesignResult(eqx.Module):
    """Result of `optimise` (and of each point of `pareto`).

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
    `kkt` (the KKT residual); `tol`; `status`, a `jaxgear.DESIGN_STATUS` item: `converged`,
    `infeasible` (a constraint is still violated when the penalty grew past
    1e6, or past `INFEASIBLE_PENALTY` = 1e3 at a stationary point of the
    violation — the projected gradient of $\\sum\\max(g_i, 0)^2$, normalised by
    its size, below `tol`; the least-violating design met is returned: least sum of
    squared relative violations), `max_iterations` (the evaluation budget
    spent), `stalled` (the line search failed in three outer iterations)
    or `solve_failed`; `message`; `evaluations`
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
    status: DESIGN_STATUS
    message: str = eqx.field(static=True)
    evaluations: int
    solves: int
    history: np.ndarray
    choice: tuple = eqx.field(static=True, default=())
    candidates: tuple = ()

    @property
    def converged(self) -> bool:
        """Whether `status` is `DESIGN_STATUS.converged`."""
        return bool(self.status == DESIGN_STATUS.converged)

    @property
    def design(self) -> dict[str, float]:
        """`{parameter: value}` (SI): the design as `jaxgear.replace` takes it."""
        return {p: float(v) for p, v in zip(self.params, self.values)}

    @property
    def violation(self) -> float:
        """The largest relative constraint violation, $\\max_i \\max(g_i, 0)$ (0 where every limit is met)."""
        return float(np.max(np.maximum(self.residuals, 0.0), initial=0.0))

    def summary(self) -> str:
        """The design, the objective and every constraint with its multiplier, as text."""
        kkt = "" if "KKT residual" in self.message else f"; KKT residual {self.kkt:.2e} (tol {self.tol:g})"
        rows = [f"status: {status_name(self.status)} ({self.message}){kkt}"]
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
