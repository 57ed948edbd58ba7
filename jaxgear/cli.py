"""Command-line interface: `jaxgear [command]` (default: the paper's case).

x64 is turned on here (the library itself never flips global JAX config).
"""

import argparse
import math
import pathlib
import sys


def _setup(cache: bool) -> None:
    import os

    if cache:
        # Runtime checks in compiled programs (equinox's error_if, used by diffrax on
        # its step grids) are host callbacks, which JAX's persistent cache does not
        # store; as NaN they are storable, and a failed check shows as a non-finite
        # state in the result's status. Read by equinox at import, so set here first.
        os.environ.setdefault("EQX_ON_ERROR", "nan")
    import jax
    import matplotlib

    matplotlib.use("Agg")  # files only, no display needed

    jax.config.update("jax_enable_x64", True)
    if cache and os.environ.get("JAXGEAR_NO_CACHE", "") in ("", "0"):
        # jaxgear owns this process: compiled solves are kept for the next run.
        from jaxgear import enable_compilation_cache

        enable_compilation_cache()


def _stiffness_report(system, out: pathlib.Path, n: int) -> None:
    import jaxgear as jg
    from jaxgear import plots

    print("Mesh stiffness (potential-energy method), paper preset")
    print(f"{'mesh':<26}{'eps':>7}{'min':>9}{'mean':>9}{'max':>9}   (1e9 N/m)   mean/B (N/(mm·µm))")
    rows = [
        ("sun–planet", jg.mesh_stiffness(system, "sun", n=n)),
        ("ring–planet, rigid ring", jg.mesh_stiffness(system, "ring", n=n, rigid_ring=True)),
    ]
    mid = math.pi / system.ring_structure.n_bolts
    rows.append(
        (
            f"ring–planet, t={float(system.ring_structure.sleeve_thickness) * 1e3:g} mm",
            jg.mesh_stiffness(system, "ring", n=n, bolt_angle=mid),
        )
    )
    width_mm = float(system.gears.sun.face_width) * 1e3
    for name, r in rows:
        print(
            f"{name:<26}{float(r.contact_ratio):7.3f}{float(r.minimum) / 1e9:9.3f}"
            f"{float(r.mean) / 1e9:9.3f}{float(r.maximum) / 1e9:9.3f}"
            f"{float(r.mean) / width_mm / 1e6:14.2f}"
        )
    path = plots.save(plots.plot_mesh_stiffness([r for _, r in rows]), out / "mesh_stiffness.png")
    print(f"saved {path}")


def _sleeve_report(system, out: pathlib.Path, n: int) -> None:
    import jaxgear as jg
    from jaxgear import plots

    study = jg.sleeve_study(system, n=n)
    print("\nRing–planet mesh vs sleeve thickness (paper Fig. 7), mesh point mid-way between bolts")
    print(f"{'t (mm)':>7}{'K_fr (1e9 N/m)':>16}{'mean k_rp (1e9 N/m)':>21}")
    for t, kfr, km in zip(study.thickness, study.k_fr, study.mean):
        print(f"{float(t) * 1e3:7.0f}{float(kfr) / 1e9:16.4f}{float(km) / 1e9:21.4f}")
    print(f"{'rigid sleeve':>23}{float(study.rim_only_mean) / 1e9:21.4f}")
    print(f"{'rigid ring':>23}{float(study.rigid_mean) / 1e9:21.4f}")
    path = plots.save(plots.plot_sleeve_study(study), out / "sleeve_study.png")
    print(f"saved {path}")


def _budget_report(system) -> None:
    import numpy as np

    import jaxgear as jg

    budget = jg.compliance_budget(system)
    t_mm = float(system.ring_structure.sleeve_thickness) * 1e3
    print(
        f"\nCompliance budget of a planet's load path (t = {t_mm:g} mm; per unit mesh force, "
        "referred to the mesh lines)"
    )
    print(f"{'part':<18}{'compliance (1e-9 m/N)':>23}{'share':>8}")
    for name, c, share in zip(budget.parts, budget.compliance, budget.share):
        print(f"{name.replace('_', ' '):<18}{float(c) * 1e9:23.3f}{float(share):8.1%}")
    print(f"{'total':<18}{float(budget.total) * 1e9:23.3f}")
    if system.ring_structure.model == "paper":
        print(
            "(ring structure: the paper's in-plane model; the 3-D finite-element reference finds the real "
            "sleeve 3-24x stiffer below t = 12 mm and 1.4-3x softer above, docs/validation.md G)"
        )
    else:
        print(
            "(ring structure: the solid model, within 2.7 % of the 3-D finite-element reference, docs/validation.md G)"
        )
    top = budget.parts[int(np.argmax(np.asarray(budget.share)))]
    if top != "ring_structure":
        print(
            f"The {top.replace('_', ' ')} dominates: a thinner sleeve changes at most "
            f"{float(budget.share[2]):.1%} of this path."
        )


def _paper_report(out: pathlib.Path, ring_model: str) -> None:
    import functools

    import jaxgear as jg

    print()
    table = jg.paper_table(functools.partial(jg.paper_system, ring_model=ring_model))
    print(table.format())
    print(
        f"(ring structure: the {ring_model} model; docs/validation.md F has this table for both ring models)"
    )
    d_ext = table.external[1] - table.external[0]
    d_int = table.internal[1] - table.internal[0]
    rise = "both coefficients rise, as the paper states" if min(d_ext, d_int) > 0 else "the coefficients move"
    more = "internal" if abs(d_int) > abs(d_ext) else "external"
    like = "as in Table II" if more == "internal" else "unlike Table II"
    print(
        f"From t = 6 to 9 mm {rise} (external {d_ext:+.5f}, internal {d_int:+.5f}: in our model the "
        f"{more} moves more, {like}). The sun and ring mesh of a planet carry the same mean load (planet "
        "torque balance), so the mean-based coefficients of both meshes coincide; their max-based values "
        "differ only by the meshes' dynamic fluctuation, so which one is larger and which moves more is a "
        "result of the error model and the ring model, not a law."
    )
    out.joinpath("table_ii.txt").write_text(table.format() + "\n")


def _sensitivity_report(system) -> None:
    import jaxgear as jg

    names = ["sleeve_thickness", "pin_tangential_error", "mesh_damping_ratio", "input_speed", "input_torque"]
    print(
        f"Sensitivity of the load-sharing coefficients (forward-mode AD through the periodic orbit), "
        f"t = {float(system.ring_structure.sleeve_thickness) * 1e3:g} mm"
    )
    print(jg.sensitivity(system, names).format())


def _sweep_report(system, out: pathlib.Path, points: int, steps: int, saves: int) -> None:
    import numpy as np

    import jaxgear as jg

    t = np.linspace(3e-3, 18e-3, points)
    table = jg.sweep(system, sleeve_thickness=t, chunk_size=8, steps_per_period=steps, saves_per_period=saves)
    print("Load-sharing coefficients (max-based, periodic steady state) against sleeve thickness")
    print(f"{'t (mm)':>7}{'external':>10}{'internal':>10}{'status':>8}")
    for i in range(len(t)):
        c = table.coefficients[i]
        print(f"{t[i] * 1e3:7.2f}{c[0]:10.5f}{c[1]:10.5f}{int(table.status_codes[i]):8d}")
    table.to_csv(out / "sweep.csv")
    table.to_npz(out / "sweep.npz")
    print(
        f"{len(t)} designs in {table.elapsed:.1f} s on {table.devices} device(s); saved {out / 'sweep.csv'}, "
        f"{out / 'sweep.npz'}"
    )


def _campbell_report(system, out: pathlib.Path, rpm_range: tuple[float, float], points: int) -> None:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    rpm = np.linspace(0.0, rpm_range[1], max(points, 2))
    diagram = jg.campbell(system, rpm * np.pi / 30.0)
    print(f"Natural frequencies (Hz) against input speed, carrier frame, 0-{rpm_range[1]:g} rpm")
    print(f"{'mode':>5} {'kind':>14} {'at rest':>9} {'at max':>9} {'sun mesh':>9} {'ring mesh':>10}")
    for j, kind in enumerate(diagram.kinds):
        f, e_s, e_r = diagram.frequencies[:, j], diagram.sun_mesh_energy[0, j], diagram.ring_mesh_energy[0, j]
        print(f"{j:5d} {kind:>14} {f[0]:9.1f} {f[-1]:9.1f} {e_s:9.1%} {e_r:10.1%}")
    for c in diagram.crossings():
        if c.excitable and c.mesh_energy >= 0.1:
            print(
                f"crossing: {c.line} x{c.harmonic} meets mode {c.mode} ({c.kind}, {c.frequency:.1f} Hz, "
                f"{c.mesh_energy:.0%} mesh energy) at {c.speed_rpm:.1f} rpm"
            )
    with open(out / "campbell.csv", "w") as fh:
        fh.write("rpm," + ",".join(f"mode_{j}_{k}_Hz" for j, k in enumerate(diagram.kinds)) + ",mesh_Hz\n")
        for i in range(rpm.size):
            row = [repr(float(rpm[i])), *(repr(float(v)) for v in diagram.frequencies[i])]
            fh.write(",".join([*row, repr(float(diagram.mesh_frequency[i]))]) + "\n")
    print(f"saved {plots.save(plots.plot_campbell(diagram), out / 'campbell.png')}, {out / 'campbell.csv'}")


def _speed_report(system, out: pathlib.Path, rpm_range: tuple[float, float], points: int) -> None:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    rpm = np.linspace(rpm_range[0], rpm_range[1], points)
    result = jg.speed_sweep(system, rpm * np.pi / 30.0)
    print("Load-sharing coefficients and dynamic factors (periodic steady state) against input speed")
    print(result.format())
    result.table.to_csv(out / "speed_sweep.csv")
    print(
        f"saved {plots.save(plots.plot_speed_sweep(result), out / 'speed_sweep.png')}, {out / 'speed_sweep.csv'}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="jaxgear", description=(__doc__ or "jaxgear").splitlines()[0])
    parser.add_argument(
        "command",
        nargs="?",
        default="paper",
        choices=["paper", "stiffness", "ring", "sensitivity", "sweep", "campbell", "speed"],
        help="paper: the paper's case, stiffness, Fig. 7 and Table II (default); "
        "stiffness: TVMS of both meshes; ring: ring mesh vs sleeve thickness (Fig. 7); "
        "sensitivity: d(coefficients)/d(parameters); sweep: coefficients over "
        "t = 3-18 mm, saved as CSV and NPZ; campbell: natural frequencies (Hz) against input "
        "speed (rpm) with the mesh and bolt-passing lines; speed: coefficients and dynamic factors "
        "against input speed, resonances flagged",
    )
    parser.add_argument(
        "--rpm",
        type=float,
        nargs=2,
        default=(300.0, 3000.0),
        metavar=("MIN", "MAX"),
        help="input-speed range in rpm (speed, campbell: from 0 to MAX)",
    )
    parser.add_argument(
        "--points", type=int, default=16, help="designs or speeds in the sweep, speed and campbell commands"
    )
    parser.add_argument(
        "--steps-per-period", type=int, default=128, help="solver steps per mesh period (sweep)"
    )
    parser.add_argument(
        "--saves-per-period", type=int, default=64, help="saved points per mesh period (sweep)"
    )
    parser.add_argument("--out", default="jaxgear-out", help="folder for figures (default: jaxgear-out)")
    parser.add_argument("--n", type=int, default=400, help="grid points per mesh cycle")
    parser.add_argument("--sleeve-thickness", type=float, default=None, help="sleeve thickness in mm")
    parser.add_argument(
        "--ring-model",
        choices=("solid", "paper"),
        default="solid",
        help="the flexible ring's model: 'solid' (default; rim, sleeve and bolted flange as a solid of "
        "revolution, validated against the 3-D finite-element reference) or 'paper' (the paper's in-plane "
        "rings)",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="do not use JAX's persistent compilation cache (default: on, in the user cache directory; "
        "JAXGEAR_NO_CACHE=1 turns it off too)",
    )
    args = parser.parse_args(argv)
    _setup(cache=not args.no_cache)
    import jaxgear as jg

    overrides = {"ring_model": args.ring_model}
    if args.sleeve_thickness is not None:
        overrides["sleeve_thickness"] = args.sleeve_thickness * 1e-3
    try:
        system = jg.paper_system(**overrides)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.command in ("paper", "stiffness"):
        _stiffness_report(system, out, args.n)
    if args.command in ("paper", "ring"):
        _sleeve_report(system, out, args.n)
        _budget_report(system)
    if args.command == "paper":
        _paper_report(out, args.ring_model)
    if args.command == "sensitivity":
        _sensitivity_report(system)
    if args.command == "sweep":
        _sweep_report(system, out, args.points, args.steps_per_period, args.saves_per_period)
    if args.command in ("campbell", "speed"):
        lo, hi = args.rpm
        if not (0.0 < lo < hi) or args.points < 2:
            print(
                f"error: --rpm {lo:g} {hi:g} --points {args.points}: need 0 < MIN < MAX and >= 2 points",
                file=sys.stderr,
            )
            return 2
        if args.command == "campbell":
            _campbell_report(system, out, (lo, hi), args.points)
        else:
            _speed_report(system, out, (lo, hi), args.points)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
