"""Periodic shooting against the transient march, scipy and a hand-written loop.

Run: `.venv/bin/python benchmarks/periodic_vs_transient.py [--json out.json]`

What is measured, on the paper's stage (`paper_system()`, float64, CPU):

1. `simulate(method="periodic")` at the default 128 steps per mesh period
   (the window's one-period segments integrated side by side, reduced by the
   planets' cyclic symmetry, with `StagedTsit5` in its second-order form,
   the mesh inputs tabulated, the orbit formed from the maps saved at the
   save times; see `jaxgear/_dynamics/periodic.py`):
   wall time (jitted, median of repeats, compile excluded and reported
   apart); also its discretisation error against 256 steps, for context;
2. `simulate()` (transient march, same grid) with the transient grown one
   fundamental period at a time: its coefficients converge to the periodic
   orbit's (the limit of the same discretisation). "Equal accuracy" is the
   first transient within 1e-9 of the orbit: the transient's coefficients
   scatter by ~1e-9 from one window position to the next (saved maxima near
   the stiffness jumps), so a tighter target is not reachable by marching;
   also reported: the first within 1e-7. Then the head-to-head: the
   periodic solve and the equal-accuracy transient, with `StagedTsit5` (the
   default) and with diffrax's `Tsit5`, timed in interleaved rounds in one
   process (min and median of each; timings on a shared machine drift by
   tens of percent between runs, so only same-round numbers are compared);
   the faster transient is the baseline of the speed-up;
3. scipy `solve_ivp` (DOP853, rtol 1e-10, restarted at every stiffness
   jump) and a hand-written fixed-step RK4 Python loop over the same
   jump-aligned grid, both calling the jitted vector field: wall time over
   one fundamental period (27 mesh periods) from the orbit, and that per
   period times the periods the equal-accuracy transient needs (marked
   "projected": linear in the number of periods).
"""

import argparse
import json
import platform
import time

import diffrax
import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import jaxgear as jg  # noqa: E402

NAMES = ("external", "internal", "mean_based_external", "dynamic_factor_external")


def timed(fn, repeats):
    t = time.perf_counter()
    out = fn()
    jax.block_until_ready(out)
    first = time.perf_counter() - t
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return out, first, float(np.median(times))


def error(ls, ref):
    return max(abs(float(getattr(ls, n)) - float(getattr(ref, n))) for n in NAMES)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the results here as JSON")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--max-fundamental-periods", type=int, default=30)
    ap.add_argument("--rounds", type=int, default=8, help="interleaved rounds of the head-to-head timing")
    args = ap.parse_args()

    s = jg.paper_system()
    tf = jg.fundamental_period(s)
    fine = jg.load_sharing(s, method=jg.Periodic(steps_per_period=256))
    per, per_compile, per_time = timed(lambda: jg.load_sharing(s, method="periodic"), args.repeats)
    disc = error(per, fine)
    print(
        f"periodic: {per_time * 1e3:.0f} ms (first call {per_compile:.1f} s), {int(per.simulation.num_steps)} "
        f"steps, Floquet radius {float(per.simulation.floquet_radius):.4f}; 128 vs 256 steps: {disc:.2e}"
    )
    ref, target = per, 1e-9

    rows = []
    equal = within = None
    for k in range(1, args.max_fundamental_periods + 1):
        ls, _, t = timed(
            lambda k=k: jg.load_sharing(s, method=jg.Transient(periods=k * tf)), max(1, args.repeats // 2)
        )
        e = error(ls, ref)
        rows.append({"transient_periods": k * tf, "seconds": t, "error": e})
        print(f"transient {k * tf:4d} + {tf} periods: {t * 1e3:6.0f} ms, error {e:.2e}")
        if within is None and e <= 1e-7:
            within = rows[-1]
        if e <= target:
            equal = rows[-1]
            break

    # The head-to-head: the periodic solve and the equal-accuracy transient
    # (with diffrax's Tsit5 and with StagedTsit5, the default), timed in
    # interleaved rounds in this one process, so that a slow spell of a shared
    # machine hits all of them; min and median over the rounds. The baseline
    # is the faster transient.
    rounds = None
    if equal is not None:
        tp = equal["transient_periods"]
        runs = {
            "periodic": lambda: jg.load_sharing(s, method="periodic"),
            "transient_staged_tsit5": lambda: jg.load_sharing(s, method=jg.Transient(periods=tp)),
            "transient_tsit5": lambda: jg.load_sharing(
                s, method=jg.Transient(periods=tp, solver=diffrax.Tsit5())
            ),
        }
        for fn in runs.values():
            jax.block_until_ready(fn())
        times = {k: [] for k in runs}
        for _ in range(args.rounds):
            for k, fn in runs.items():
                t = time.perf_counter()
                jax.block_until_ready(fn())
                times[k].append(time.perf_counter() - t)
        rounds = {
            k: {"min_seconds": float(np.min(v)), "median_seconds": float(np.median(v))}
            for k, v in times.items()
        }
        for k, v in rounds.items():
            print(
                f"{k}: min {v['min_seconds'] * 1e3:.0f} ms, median {v['median_seconds'] * 1e3:.0f} ms "
                f"({args.rounds} interleaved rounds)"
            )
        best = min(("transient_staged_tsit5", "transient_tsit5"), key=lambda k: rounds[k]["median_seconds"])
        equal = dict(equal, interleaved_rounds=rounds, baseline=best)

    # Baselines outside jaxgear's solver, on the same vector field.
    model = per.simulation.model
    f = jax.jit(lambda t, y: model.vector_field(t, y))
    rhs = lambda t, y: np.asarray(f(t, jnp.asarray(y)))  # noqa: E731
    y0 = np.asarray(jg.simulate(s, method="periodic").ys[0])
    offsets = np.sort(np.asarray(jg.jump_phases(model)))
    cuts = np.unique(np.concatenate([k + offsets for k in range(tf)] + [[0.0, float(tf)]]))
    t = time.perf_counter()
    y, nfev = y0.copy(), 0
    for a, b in zip(cuts[:-1], cuts[1:]):
        r = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-10, atol=1e-12)
        y, nfev = r.y[:, -1], nfev + r.nfev
    scipy_time = time.perf_counter() - t
    grid = np.asarray(jg.time_grid(model, tf, 128))
    t = time.perf_counter()
    y = jnp.asarray(y0)
    for a, b in zip(grid[:-1], grid[1:]):
        h = b - a
        k1 = f(a, y)
        k2 = f(a + h / 2, y + h / 2 * k1)
        k3 = f(a + h / 2, y + h / 2 * k2)
        k4 = f(b, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    y.block_until_ready()
    loop_time = time.perf_counter() - t
    need = (equal or rows[-1])["transient_periods"] + tf
    print(
        f"scipy DOP853 over {tf} periods: {scipy_time:.2f} s ({nfev} evaluations); projected to {need}: "
        f"{scipy_time * need / tf:.1f} s"
    )
    print(
        f"hand-written RK4 loop over {tf} periods: {loop_time:.2f} s; projected to {need}: "
        f"{loop_time * need / tf:.1f} s"
    )

    result = {
        "machine": platform.platform(),
        "processor": platform.processor(),
        "jax": jax.__version__,
        "device": str(jax.devices()[0]),
        "fundamental_period": tf,
        "periodic": {
            "seconds": per_time,
            "first_call_seconds": per_compile,
            "discretisation_error_128_vs_256_steps": disc,
        },
        "equal_accuracy_tolerance": target,
        "transient_scan": rows,
        "transient_equal_accuracy": equal,
        "transient_within_1e-7": within,
        "speedup_equal_accuracy_median": None
        if rounds is None
        else (rounds[equal["baseline"]]["median_seconds"] / rounds["periodic"]["median_seconds"]),
        "speedup_equal_accuracy_min": None
        if rounds is None
        else (rounds[equal["baseline"]]["min_seconds"] / rounds["periodic"]["min_seconds"]),
        "speedup_within_1e-7": None if within is None else within["seconds"] / per_time,
        "scipy_dop853_one_period_seconds": scipy_time,
        "scipy_dop853_projected_seconds": scipy_time * need / tf,
        "hand_rk4_loop_one_period_seconds": loop_time,
        "hand_rk4_loop_projected_seconds": loop_time * need / tf,
    }

    def fmt(x):
        return "n/a (not reached)" if x is None else f"{x:.1f}x"

    print(
        f"speed-up of the periodic solve at equal accuracy ({target:g}), interleaved rounds: "
        f"{fmt(result['speedup_equal_accuracy_median'])} (medians), {fmt(result['speedup_equal_accuracy_min'])} "
        f"(minima); {fmt(result['speedup_within_1e-7'])} against the first transient within 1e-7 "
        f"(separate timings)"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)


if __name__ == "__main__":
    main()
