"""`optimise` and `design`: the sleeve thickness alone, and the constrained design with its Pareto front."""

import math

import jax
import numpy as np

import jaxgear as jg
from jaxgear import plots
from jaxgear._io.overrides import parameter_value
from jaxgear._system.ranges import sleeve_range

from ._common import Output, SolveFailed, as_floats, mm_to_m, progress_line
from ._studies import parse_tolerances

#: Start points of `jaxgear optimise` by default: the coefficient is not convex in the sleeve
#: thickness (docs/validation.md M), so the stage's own thickness and three points of the range.
OPTIMISE_STARTS = 4


def optimise_report(system, out: Output, args) -> dict:

    lo, hi = sleeve_range(system) if args.bounds is None else (mm_to_m(b) for b in args.bounds)
    k_min = None
    constraints = []
    if args.min_stiffness_at is not None:
        k_min = float(
            jg.ring_mesh_stiffness(jg.replace(system, sleeve_thickness=mm_to_m(args.min_stiffness_at)))
        )
        constraints.append(jg.Limit(jg.RingMeshStiffness(), lower=k_min))
    starts = OPTIMISE_STARTS if args.starts is None else args.starts
    if args.max_evaluations < 1 or starts < 1:
        raise ValueError(
            f"--starts {starts} --max-evaluations {args.max_evaluations} is invalid: both must be >= 1"
        )
    progress_line(
        f"optimise the sleeve thickness in [{lo * 1e3:g}, {hi * 1e3:g}] mm, at most {args.max_evaluations} evaluations"
    )
    method = jg.Periodic(steps_per_period=args.steps_per_period, saves_per_period=args.saves_per_period)
    res = jg.optimise(
        system,
        {"sleeve_thickness": (lo, hi)},
        jg.Coefficient("internal"),
        constraints,
        max_evaluations=args.max_evaluations,
        starts=starts,
        method=method,
    )
    if bool(res.status == jg.DESIGN_STATUS.solve_failed):
        raise SolveFailed(f"a solve in the optimisation failed: {res.message}")
    t = float(res.values[0])
    stiffness = (
        float(res.constraint_values[0])
        if k_min is not None
        else float(jg.ring_mesh_stiffness(jg.replace(system, sleeve_thickness=t)))
    )
    print(
        f"Sleeve design (augmented Lagrangian, optax L-BFGS inside, best of {starts} start(s); "
        "objective: internal coefficient)"
    )
    name = (
        "optimum"
        if res.converged
        else f"best of {res.evaluations} evaluations, NOT converged ({res.message}; raise --max-evaluations):"
    )
    at_bound = min(t - lo, hi - t) <= 1e-3 * (hi - lo)
    print(
        f"{name} t = {t * 1e3:.3f} mm: internal {res.objective:.5f}, ring mesh {stiffness / 1e9:.4f}e9 N/m"
        + (f" ({res.message}{', at a bound of the range' if at_bound else ''})" if res.converged else "")
    )
    if k_min is not None:
        print(
            f"limit {k_min / 1e9:.4f}e9 N/m (a {args.min_stiffness_at:g} mm sleeve), violation {res.violation:.2e}"
        )
    else:
        print("no stiffness limit: nothing but the bounds opposes a thinner sleeve")
    out.csv(
        "optimise_history.csv",
        ["evaluation", "sleeve_thickness_mm", "objective", "largest_residual"],
        zip(np.arange(res.history.shape[0]), res.history[:, 0] * 1e3, res.history[:, 1], res.history[:, 2]),
    )
    return {
        "converged": res.converged,
        "status": jg.status_name(res.status),
        "convergence": res.message,
        "sleeve_thickness_mm": t * 1e3,
        "internal": res.objective,
        "ring_mesh_stiffness_N_per_m": stiffness,
        "min_stiffness_N_per_m": k_min,
        "violation": res.violation,
        "evaluations": int(res.evaluations),
        "history_sleeve_thickness_mm": as_floats(res.history[:, 0] * 1e3),
        "history_objective": as_floats(res.history[:, 1]),
    }


def parse_variables(specs: list[str], system) -> dict:
    # `--vary NAME=MIN:MAX`, NAME a parameter with the unit suffix of any unit its quantity takes.
    if not specs:  # the sleeve's thickness over its default range and its height over 40-100 mm
        return {"sleeve_thickness": sleeve_range(system), "sleeve_height": (40e-3, 100e-3)}
    variables = {}
    for spec in specs:
        key, sep, span = spec.partition("=")
        lo, sep2, hi = span.partition(":")
        try:
            if not (sep and sep2):
                raise ValueError("it is invalid: it must be NAME=MIN:MAX, e.g. sleeve_thickness_mm=3:18")
            name, lower = parameter_value(key.strip(), lo, "--vary")
            _, upper = parameter_value(key.strip(), hi, "--vary")
        except ValueError as e:
            reason = str(e).split(" is invalid: ", 1)[-1]
            raise ValueError(f"--vary {spec!r} is invalid: {reason}") from None
        variables[name] = (lower, upper)
    return variables


def design_problem(system, args):
    # The objective and the limits of the `design` command as jaxgear terms.

    if args.objective == "sleeve_mass":
        if args.robust is not None:
            raise ValueError("--robust is invalid with --objective sleeve_mass: it takes a coefficient")
        objective = jg.SleeveMass()
    elif args.objective not in jg.OUTPUTS:
        raise ValueError(
            f"--objective {args.objective!r} is invalid: it must be sleeve_mass or one of {list(jg.OUTPUTS)}"
        )
    elif args.robust is not None:
        if not 0.0 < args.robust < 1.0 or args.robust_samples < 2:
            raise ValueError(
                f"--robust {args.robust:g} --robust-samples {args.robust_samples} is invalid: need 0 < Q < 1 and "
                ">= 2 samples"
            )
        tolerances = tuple(parse_tolerances(args.tolerance))
        key = jax.random.key(args.seed)
        objective = jg.RobustCoefficient(
            tolerances, args.robust_samples, key, q=args.robust, output=args.objective
        )
    else:
        objective = jg.Coefficient(args.objective)
    constraints = []
    for flag, term, value, scale in (
        ("--sleeve-stress-max", jg.SleeveStress(), args.sleeve_stress_max, 1e6),
        ("--rim-stress-max", jg.RimStress(), args.rim_stress_max, 1e6),
        ("--deflection-max", jg.RingDeflection(), args.deflection_max, 1e-6),
    ):
        if value is not None:
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{flag} {value:g} is invalid: it must be a positive number")
            constraints.append(jg.Limit(term, upper=value * scale))
    if args.min_stiffness_at is not None:
        k_min = float(
            jg.ring_mesh_stiffness(jg.replace(system, sleeve_thickness=mm_to_m(args.min_stiffness_at)))
        )
        constraints.append(jg.Limit(jg.RingMeshStiffness(), lower=k_min))
    return objective, constraints


def design_summary(design) -> dict:
    return {
        "status": jg.status_name(design.status),
        "message": design.message,
        "values_SI": dict(zip(design.params, as_floats(design.values))),
        "bounds_SI": {p: list(b) for p, b in zip(design.params, design.bounds)},
        "objective": design.objective_name,
        "objective_value": float(design.objective),
        "constraints": [
            {"name": n, "value": float(v), "residual": float(g), "multiplier": float(m), "active": bool(a)}
            for n, v, g, m, a in zip(
                design.constraints,
                design.constraint_values,
                design.residuals,
                design.multipliers,
                design.active,
            )
        ],
        "kkt": float(design.kkt),
        "tol": float(design.tol),
        "evaluations": int(design.evaluations),
        "solves": int(design.solves),
    }


def design_report(system, out: Output, args) -> dict:

    variables = parse_variables(args.vary, system)
    objective, constraints = design_problem(system, args)
    if args.front is not None and args.front < 3:
        raise ValueError(f"--front {args.front} is invalid: a front needs >= 3 points")
    if args.front is not None and args.objective == "sleeve_mass":
        raise ValueError(
            "--front is invalid with --objective sleeve_mass: the front is against the sleeve mass"
        )
    starts, evaluations = (1 if args.starts is None else args.starts), args.max_evaluations
    if starts < 1 or evaluations < 1:
        raise ValueError(f"--starts {starts} --max-evaluations {evaluations} is invalid: both must be >= 1")
    method = jg.Periodic(steps_per_period=args.steps_per_period, saves_per_period=args.saves_per_period)
    names = ", ".join(f"{p} in [{lo:g}, {hi:g}]" for p, (lo, hi) in variables.items())
    progress_line(f"design: minimise {objective.name} over {names} (SI), {len(constraints)} limit(s)")
    design = jg.optimise(
        system,
        variables=variables,
        objective=objective,
        constraints=constraints,
        starts=starts,
        max_evaluations=evaluations,
        method=method,
    )
    print(f"Constrained design (augmented Lagrangian, optax L-BFGS inside; objective: {objective.name})")
    print(design.summary())
    params = list(design.params)
    out.csv("design_history.csv", [*params, "objective", "largest_residual"], design.history)
    result = design_summary(design)
    if not design.converged:
        raise SolveFailed(f"the design did not converge: {jg.status_name(design.status)} ({design.message})")
    if args.front is not None:
        progress_line(f"design: the front of {objective.name} against the sleeve mass, {args.front} points")
        front = jg.pareto(
            system,
            (objective, jg.SleeveMass()),
            variables,
            constraints,
            points=args.front,
            starts=starts,
            max_evaluations=evaluations,
            method=method,
        )
        print(f"\nPareto front: {objective.name} against the sleeve mass (kg)")
        print(front.format())
        out.csv(
            "pareto_front.csv",
            [*params, objective.name.replace(" ", "_"), "sleeve_mass_kg", "epsilon_kg", "converged"],
            [
                [*map(float, v), float(a), float(b), float(e), float(bool(s == jg.DESIGN_STATUS.converged))]
                for v, a, b, e, s in zip(front.values, front.first, front.second, front.epsilon, front.status)
            ],
        )
        out.figure(plots.plot_pareto(front, ylabel="sleeve mass (kg)"), "pareto_front.png")
        result["front"] = {
            "objectives": list(front.objectives),
            "first": as_floats(front.first),
            "second_kg": as_floats(front.second),
            "epsilon_kg": as_floats(front.epsilon),
            "values_SI": [as_floats(v) for v in front.values],
            "status": [jg.status_name(st) for st in front.status],
            "evaluations": int(front.evaluations),
        }
    return result
