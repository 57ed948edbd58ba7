"""A sleeve design: the paper's stage, sleeve thickness and height free, a stress limit, and the
front of the p95 internal load-sharing coefficient against the sleeve's mass.

    EQX_ON_ERROR=nan python examples/sleeve_design.py

Writes examples/sleeve_design.json (and sleeve_design.png with matplotlib), the front of the
p95 internal coefficient against the sleeve's mass, its first anchor the optimum under the
stress limit alone. The stress limit is
stated, not looked up: a 42CrMo4 quenched-and-tempered sleeve, tensile strength R_m = 900 MPa,
fatigue strength taken as 0.45 R_m = 405 MPa (a common estimate for steel in reversed bending),
over an assumed notch factor K_t = 2.5 at the sleeve's fillets, an application factor
K_A = 1.5 on the torque and a safety factor S = 2: the nominal (hot-spot) peak von Mises stress
under the nominal mesh force may be at most 405 / (2.5 * 1.5 * 2) = 54 MPa. The tolerance
distribution: pin-hole tangential positions uniform within +-20 um, ring-mesh error amplitudes
+-2 um, planet tooth thickness normal with 5 um standard deviation (common random numbers).
The dynamics use the paper's own in-plane ring model (the stress always comes from the solid
model of the ring structure); the p95 is over 8 draws; 4 front points, each anchor from 3
starts (the coefficient is not convex in the sleeve's dimensions). 21-28 minutes on two CPU cores
(each evaluation is 8 forward-mode solves and a solid-ring stress). The result (examples/sleeve_design.json): the
lightest design under the stress limit is also the best in p95; the p95 anchor's starts
stopped at a local minimum that design beats, so `pareto` solved it again from there
(`front.restarts`), and the front is that one design to within the solves' tolerance.
"""

import json
import pathlib
import time

import jax

jax.config.update("jax_enable_x64", True)


import jaxgear as jg  # noqa: E402

R_M, FATIGUE_RATIO, K_T, K_A, SAFETY = 900e6, 0.45, 2.5, 1.5, 2.0
STRESS_LIMIT = R_M * FATIGUE_RATIO / (K_T * K_A * SAFETY)  # 54 MPa
TOLERANCES = (
    jg.Tolerance.uniform("pin_tangential", 20e-6),
    jg.Tolerance.uniform("ring_mesh_error", 2e-6),
    jg.Tolerance.normal("tooth_thickness_error", 5e-6),
)
VARIABLES = {"sleeve_thickness": (3e-3, 18e-3), "sleeve_height": (40e-3, 100e-3)}
SETTINGS = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))


def main():
    """`(summary dict, ParetoFront)`: the front's first anchor is the optimum under the stress limit alone."""
    system = jg.paper_system(ring_model="paper")
    objective = jg.RobustCoefficient(
        TOLERANCES, 8, jax.random.key(2019), q=0.95, output="internal", chunk_size=8
    )
    stress = jg.Limit(jg.SleeveStress(), upper=STRESS_LIMIT)
    start = time.perf_counter()
    points, starts = 4, 3
    # The coefficient is not convex in the sleeve's dimensions: each anchor from several starts.
    front = jg.pareto(
        system, (objective, jg.SleeveMass()), VARIABLES, [stress], points=points, starts=starts, **SETTINGS
    )
    elapsed = time.perf_counter() - start
    best = front.designs[0]
    out = {
        "system": "paper_system(ring_model='paper')",
        "objective": objective.name,
        "stress_limit_Pa": STRESS_LIMIT,
        "optimum": {
            "status": jg.status_name(best.status),
            "message": best.message,
            "values": dict(zip(best.params, best.values.tolist())),
            "objective": best.objective,
            "constraints": dict(zip(best.constraints, best.constraint_values.tolist())),
            "active": dict(zip(best.constraints, best.active.tolist())),
            "multipliers": dict(zip(best.constraints, best.multipliers.tolist())),
            "evaluations": best.evaluations,
            "other_starts": [
                {"values": c.values.tolist(), "objective": c.objective, "status": jg.status_name(c.status)}
                for c in best.candidates
            ],
        },
        "front": {
            "objective": front.first.tolist(),
            "sleeve_mass_kg": front.second.tolist(),
            "values": front.values.tolist(),
            "epsilon_kg": front.epsilon.tolist(),
            "status": [jg.status_name(st) for st in front.status],
            "dominated": front.dominated.tolist(),
            "evaluations": front.evaluations,
            "rounds": front.rounds,
            "anchor_restarts": front.restarts,
        },
        "elapsed_s": elapsed,
    }
    return out, front


if __name__ == "__main__":
    result, front = main()
    here = pathlib.Path(__file__).resolve().parent
    name = "sleeve_design"
    (here / f"{name}.json").write_text(json.dumps(result, indent=2, default=float) + "\n")
    print(json.dumps(result["optimum"], indent=2, default=float))
    print(front.format())
    print(f"{result['elapsed_s']:.0f} s")
    try:
        import matplotlib

        matplotlib.use("Agg")
        from jaxgear import plots

        ax = plots.plot_pareto(front, xlabel=result["objective"], ylabel="sleeve mass (kg)")
        plots.save(ax, here / f"{name}.png")
    except ImportError:
        pass
