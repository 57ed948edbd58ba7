"""Command-line interface: `jaxgear [command] [options]` (default: the paper's case).

Every command takes a design (`--design FILE`, default the paper preset),
`--set key=value` overrides in the file's units, `--json` (results on
stdout as JSON, nothing else there) and `--out DIR` (figures with their data
as CSV). Exit codes: 0 done, 1 a solve failed (its status message printed),
2 bad input (one line naming the key). Files are written only when the
command succeeds. x64 is turned on here (the library itself never flips
global JAX config).
"""

import argparse
import contextlib
import inspect
import json
import math
import pathlib
import shutil
import sys
import tempfile
import time

_COMMANDS = {
    "paper": "the paper's case: both meshes' stiffness, the ring mesh against sleeve thickness (Fig. 7), "
    "the compliance budget and Table II beside the paper's (default; the paper preset only)",
    "run": "the main job for any design FILE: mesh stiffness, ring, modes, load sharing (periodic orbit, "
    "Fig. 8), compliance budget, figures",
    "stiffness": "time-varying mesh stiffness of both meshes (N/m), Fig. 7's rigid and flexible ring",
    "ring": "ring-planet mesh against sleeve thickness t = 3-18 mm (Fig. 7) and the compliance budget",
    "modes": "natural frequencies (Hz) and mode kinds, meshes at their cycle-mean stiffness",
    "simulate": "the periodic steady state: load-sharing coefficients of both meshes, each planet over time "
    "(Fig. 8)",
    "sensitivity": "d(coefficients)/d(parameters) by forward-mode AD, physical units and elasticities",
    "sweep": "coefficients over sleeve thickness t = 3-18 mm (--points), saved as CSV and NPZ",
    "campbell": "natural frequencies (Hz) against input speed (rpm) with the mesh-harmonic and bolt-passing "
    "lines and their crossings",
    "speed": "coefficients and dynamic factors against input speed (--rpm MIN MAX, --points), resonances flagged",
    "optimise": "optax design of the sleeve thickness within --bounds MIN MAX (mm): the smallest internal "
    "coefficient, optionally keeping the ring-mesh stiffness of a --min-stiffness-at T (mm) sleeve",
    "tolerance": "Monte Carlo load sharing over manufacturing tolerances (--tolerance FIELD_um=uniform:W, "
    "--samples N, --seed S): mean, std, p95, p99, max of both coefficients",
    "design": "constrained design over several parameters (--vary NAME_mm=MIN:MAX, repeatable; default "
    "sleeve thickness 3-18 mm and height 40-100 mm): the smallest --objective (a coefficient, or its "
    "--robust Q quantile over the --tolerance distribution) under --sleeve-stress-max / --rim-stress-max "
    "(MPa), --deflection-max (um) and --min-stiffness-at T (mm) limits, with every constraint's value, "
    "multiplier and activity; --front N adds the Pareto front against the sleeve mass (N points)",
}
_SENSITIVITY_PARAMS = (
    "sleeve_thickness",
    "pin_tangential",
    "mesh_damping_ratio",
    "input_speed",
    "input_torque",
)


class _SolveFailed(Exception):
    pass


def _setup(cache: bool) -> None:
    import os

    if cache:
        # Runtime checks in compiled programs (equinox's error_if, used by diffrax on
        # its step grids and save times) are host callbacks, which JAX's persistent
        # cache does not store; as NaN they are storable, and a failed check shows as
        # a non-finite state in the result's status.
        os.environ.setdefault("EQX_ON_ERROR", "nan")
        _errors_as_nan()
    import jax
    import matplotlib

    matplotlib.use("Agg")  # files only, no display needed

    jax.config.update("jax_enable_x64", True)
    # A cache folder the caller set already (JAX_COMPILATION_CACHE_DIR, or jax.config in a
    # process that calls main()) is kept: theirs wins over ours.
    configured = getattr(jax.config, "jax_compilation_cache_dir", None)
    if cache and not configured and os.environ.get("JAXGEAR_NO_CACHE", "") in ("", "0"):
        # jaxgear owns this process: compiled solves are kept for the next run.
        from jaxgear import enable_compilation_cache

        enable_compilation_cache()


def _errors_as_nan() -> None:
    # Equinox reads EQX_ON_ERROR once, when it is imported, and `jaxgear.cli` is only
    # reached through `import jaxgear`, which imports equinox: the variable set above
    # comes too late for this process (it still reaches the processes we start). Without
    # this, no solve of the command line was stored in the cache: its periodic program
    # held diffrax's step-grid checks as callbacks (measured: the main job took 29 s with
    # the cache filled). equinox has no public setter, so its module value is set here,
    # where it exists and the user has not asked for another mode;
    # tests/test_cli.py checks that the periodic solve is stored.
    import importlib
    import os

    errors = importlib.import_module("equinox._errors")
    if os.environ.get("EQX_ON_ERROR") == "nan" and getattr(errors, "EQX_ON_ERROR", None) == "raise":
        setattr(errors, "EQX_ON_ERROR", "nan")


class _Output:
    """Files of one command: written to a staging folder, moved into `--out` only on success."""

    def __init__(self, out: pathlib.Path):
        self.out = out
        self._stage = pathlib.Path(tempfile.mkdtemp(prefix=".jaxgear-"))
        self.names: list[str] = []

    def path(self, name: str) -> pathlib.Path:
        self.names.append(name)
        return self._stage / name

    def figure(self, ax, name: str) -> None:
        from jaxgear import plots

        plots.save(ax, self.path(name))

    def csv(self, name: str, header: list[str], rows) -> None:
        with open(self.path(name), "w") as fh:
            fh.write(",".join(header) + "\n")
            for row in rows:
                fh.write(",".join(repr(float(v)) for v in row) + "\n")

    def commit(self) -> list[str]:
        self.out.mkdir(parents=True, exist_ok=True)
        written = []
        for name in self.names:
            target = self.out / name
            shutil.move(str(self._stage / name), target)
            written.append(str(target))
        self.discard()
        return written

    def discard(self) -> None:
        shutil.rmtree(self._stage, ignore_errors=True)


def _progress(message: str) -> None:
    print(f"[jaxgear {time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def _floats(x):
    import numpy as np

    a = np.asarray(x, dtype=float)
    return a.tolist()


def _host(tree):
    """`tree` with its arrays on the host (NumPy): iterating or reducing a device array
    compiles a program of its own (`unstack`, `reduce_min`, ...) in every process."""
    import jax
    import numpy as np

    return jax.tree.map(lambda x: np.asarray(x) if isinstance(x, jax.Array) else x, tree)


def _mm(x) -> float:
    return float(x) * 1e3


def _mm_to_m(x: float) -> float:
    # A decimal shift, as in design files: 18 mm is 18e-3 m exactly (18 * 1e-3 is not), so the
    # same bounds typed here and in Python give the same compiled program and the same numbers.
    import decimal

    return float(decimal.Decimal(repr(float(x))).scaleb(-3))


# --------------------------------------------------------------------------- reports


def _stiffness(system, out: _Output, n: int) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    _progress("mesh stiffness (potential-energy method)")
    mid = math.pi / system.ring_structure.n_bolts
    rows = [
        ("sun", "sun–planet", _host(jg.mesh_stiffness(system, "sun", n=n))),
        (
            "ring_rigid",
            "ring–planet, rigid ring",
            _host(jg.mesh_stiffness(system, "ring", n=n, rigid_ring=True)),
        ),
        (
            "ring",
            f"ring–planet, t={_mm(system.ring_structure.sleeve_thickness):g} mm",
            _host(jg.mesh_stiffness(system, "ring", n=n, bolt_angle=mid)),
        ),
    ]
    print("Mesh stiffness (potential-energy method)")
    print(f"{'mesh':<26}{'eps':>7}{'min':>9}{'mean':>9}{'max':>9}   (1e9 N/m)   mean/B (N/(mm·µm))")
    width_mm = _mm(system.gears.sun.face_width)
    result = {}
    for key, name, r in rows:
        k_min, k_max = float(np.min(r.stiffness)), float(np.max(r.stiffness))
        print(
            f"{name:<26}{float(r.contact_ratio):7.3f}{k_min / 1e9:9.3f}"
            f"{float(r.mean) / 1e9:9.3f}{k_max / 1e9:9.3f}"
            f"{float(r.mean) / width_mm / 1e6:14.2f}"
        )
        result[key] = {
            "contact_ratio": float(r.contact_ratio),
            "min_N_per_m": k_min,
            "mean_N_per_m": float(r.mean),
            "max_N_per_m": k_max,
        }
    result["ring"]["bolt_angle_rad"] = mid
    out.figure(plots.plot_mesh_stiffness([r for _, _, r in rows]), "mesh_stiffness.png")
    header = ["phase"] + [f"{key}_N_per_m" for key, _, _ in rows]
    data = zip(rows[0][2].phase, *(r.stiffness for _, _, r in rows))
    out.csv("mesh_stiffness.csv", header, data)
    result["teeth"] = _teeth(system, out)
    return result


def _teeth(system, out: _Output) -> dict:
    # The generated tooth of each member: root, form and base circles, undercut; figure and CSV.
    import jaxgear as jg
    from jaxgear import plots

    model = system.tooth_model
    print(
        f"\nTeeth as cut (ISO 53 rack; ring: {system.gears.ring.cutter_teeth}-tooth pinion-type cutter); "
        f"stiffness model: {model.profile} profile, plane {model.plane}"
    )
    print(f"{'member':<8}{'root r (mm)':>13}{'form r (mm)':>13}{'base r (mm)':>13}{'theta_f (rad)':>15}")
    result, columns, header, profiles, labels = {}, [], [], [], []
    for name, gear in (
        ("sun", system.gears.sun),
        ("planet", system.gears.planet),
        ("ring", system.gears.ring),
    ):
        profile = jg.tooth_profile(gear)
        profiles.append(profile)
        labels.append(f"{name}, z = {gear.n_teeth}")
        result[name] = {
            "root_radius_m": float(profile.root_radius),
            "form_radius_m": float(profile.form_radius),
            "base_radius_m": float(profile.base_radius),
            "tip_radius_m": float(profile.tip_radius),
            "root_half_angle_rad": float(profile.root_half_angle),
            "undercut": bool(profile.undercut),
        }
        print(
            f"{name:<8}{_mm(profile.root_radius):13.3f}{_mm(profile.form_radius):13.3f}"
            f"{_mm(profile.base_radius):13.3f}{float(profile.root_half_angle):15.5f}"
        )
        x, y = _host(profile.xy())
        columns += [[_mm(v) for v in x], [_mm(v) for v in y], [float(v) for v in _host(profile.segment)]]
        header += [f"{name}_x_mm", f"{name}_y_mm", f"{name}_segment"]
    result["model"] = {"profile": model.profile, "plane": model.plane}
    out.figure(plots.plot_tooth_profiles(profiles, labels), "tooth_profiles.png")
    out.csv("tooth_profiles.csv", header, zip(*columns))
    return result


def _sleeve(system, out: _Output, n: int) -> dict:
    import jaxgear as jg
    from jaxgear import plots

    _progress("ring-planet mesh against sleeve thickness")
    study = _host(jg.sleeve_study(system, n=n))
    print("\nRing–planet mesh vs sleeve thickness (paper Fig. 7), mesh point mid-way between bolts")
    print(f"{'t (mm)':>7}{'K_fr (1e9 N/m)':>16}{'mean k_rp (1e9 N/m)':>21}")
    for t, kfr, km in zip(study.thickness, study.k_fr, study.mean):
        print(f"{float(t) * 1e3:7.0f}{float(kfr) / 1e9:16.4f}{float(km) / 1e9:21.4f}")
    print(f"{'rigid sleeve':>23}{float(study.rim_only_mean) / 1e9:21.4f}")
    print(f"{'rigid ring':>23}{float(study.rigid_mean) / 1e9:21.4f}")
    out.figure(plots.plot_sleeve_study(study), "sleeve_study.png")
    out.csv(
        "sleeve_study.csv",
        ["sleeve_thickness_mm", "k_fr_N_per_m", "mean_ring_mesh_N_per_m"],
        zip([_mm(t) for t in study.thickness], study.k_fr, study.mean),
    )
    return {
        "sleeve_thickness_mm": [_mm(t) for t in study.thickness],
        "k_fr_N_per_m": _floats(study.k_fr),
        "mean_ring_mesh_N_per_m": _floats(study.mean),
        "rigid_sleeve_mean_N_per_m": float(study.rim_only_mean),
        "rigid_ring_mean_N_per_m": float(study.rigid_mean),
    }


def _budget(system, out: _Output) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    budget = _host(jg.compliance_budget(system))
    t_mm = _mm(system.ring_structure.sleeve_thickness)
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
    ax = plots.plot_compliance_budget(budget, title=f"compliance budget, t = {t_mm:g} mm")
    out.figure(ax, "compliance_budget.png")
    with open(out.path("compliance_budget.csv"), "w") as fh:
        fh.write("part,compliance_m_per_N,share\n")
        for name, c, share in zip(budget.parts, budget.compliance, budget.share):
            fh.write(f"{name},{float(c)!r},{float(share)!r}\n")
    return {
        "parts": list(budget.parts),
        "compliance_m_per_N": _floats(budget.compliance),
        "share": _floats(budget.share),
        "total_m_per_N": float(budget.total),
    }


def _modes(system, out: _Output) -> dict:
    import jaxgear as jg

    _progress("natural modes")
    m = jg.modes(system)
    print("\nNatural frequencies (meshes at their cycle-mean stiffness, carrier at rest)")
    print(f"{'mode':>5} {'kind':>14} {'f (Hz)':>10}")
    for j, (f, kind) in enumerate(zip(m.frequencies, m.kinds)):
        print(f"{j:5d} {kind:>14} {float(f):10.2f}")
    return {"frequencies_Hz": _floats(m.frequencies), "kinds": list(m.kinds)}


def _load_sharing(system, out: _Output) -> dict:
    import jaxgear as jg
    from jaxgear import plots

    _progress("periodic steady state (first call compiles: seconds to a minute)")
    ls = jg.load_sharing(system)
    ok = bool(ls.status == jg.STATUS.successful)
    # The coefficients and dynamic factors of both meshes: the names the speed sweep reports.
    result: dict[str, object] = {name: float(getattr(ls, name)) for name in jg.SPEED_OUTPUTS}
    result.update(
        per_planet_external=_floats(ls.per_planet_external),
        per_planet_internal=_floats(ls.per_planet_internal),
        message=ls.message,
        successful=ok,
    )
    if not ok:
        raise _SolveFailed(f"the load-sharing solve failed: {ls.message}")
    print("\nLoad sharing (periodic steady state)")
    print(f"{'':<22}{'external (sun)':>16}{'internal (ring)':>17}")
    for label, a, b in (
        ("max-based", ls.external, ls.internal),
        ("mean-based", ls.mean_based_external, ls.mean_based_internal),
        ("dynamic factor", ls.dynamic_factor_external, ls.dynamic_factor_internal),
    ):
        print(f"{label:<22}{float(a):16.5f}{float(b):17.5f}")
    for n, (a, b) in enumerate(zip(ls.per_planet_external, ls.per_planet_internal)):
        print(f"{f'planet {n + 1}, max':<22}{float(a):16.5f}{float(b):17.5f}")
    time_s, sun, ring = plots.planet_shares(ls)
    out.figure(plots.plot_load_sharing(ls), "load_sharing.png")
    planets = sun.shape[1]
    header = ["time_s"] + [f"sun_planet_{n + 1}" for n in range(planets)]
    header += [f"ring_planet_{n + 1}" for n in range(planets)]
    out.csv("load_sharing.csv", header, zip(time_s, *sun.T, *ring.T))
    return result


def _paper(out: _Output, ring_model: str) -> dict:
    import functools

    import jaxgear as jg

    _progress("Table II: the load-sharing coefficients at t = 6 and 9 mm")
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
    out.path("table_ii.txt").write_text(table.format() + "\n")
    return {
        "sleeve_thickness_mm": [_mm(t) for t in table.thickness],
        "external": _floats(table.external),
        "internal": _floats(table.internal),
    }


def _sensitivity(system) -> dict:
    import jaxgear as jg

    _progress("sensitivities (forward-mode AD through the periodic orbit)")
    s = jg.sensitivity(system, list(_SENSITIVITY_PARAMS))
    print(
        f"Sensitivity of the load-sharing coefficients (forward-mode AD through the periodic orbit), "
        f"t = {_mm(system.ring_structure.sleeve_thickness):g} mm"
    )
    print(s.format())
    return {
        "parameters": list(s.params),
        "units": list(s.units),
        "values": _floats(s.values),
        "outputs": list(s.outputs),
        "derivative": _floats(s.derivative),
        "elasticity": _floats(s.elasticity),
    }


def _sweep(system, out: _Output, points: int, steps: int, saves: int) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear._system.ranges import sleeve_range

    t = np.linspace(*sleeve_range(system), points)
    _progress(f"sweep of {points} sleeve thicknesses")
    method = jg.Periodic(steps_per_period=steps, saves_per_period=saves)
    table = jg.sweep(system, {"sleeve_thickness": t}, chunk_size=8, method=method)
    print("Load-sharing coefficients (max-based, periodic steady state) against sleeve thickness")
    print(f"{'t (mm)':>7}{'external':>10}{'internal':>10}{'status':>8}")
    for i in range(len(t)):
        c = table.coefficients[i]
        print(f"{t[i] * 1e3:7.2f}{c[0]:10.5f}{c[1]:10.5f}{int(table.status_codes[i]):8d}")
    table.to_csv(out.path("sweep.csv"))
    table.to_npz(out.path("sweep.npz"))
    from jaxgear import plots

    out.figure(plots.plot_sweep(table), "sweep.png")
    print(f"{len(t)} designs in {table.elapsed:.1f} s on {table.devices} device(s)")
    return {
        "sleeve_thickness_mm": (t * 1e3).tolist(),
        "external": _floats(table.coefficients[:, 0]),
        "internal": _floats(table.coefficients[:, 1]),
        "status": [int(s) for s in table.status_codes],
    }


def _campbell(system, out: _Output, rpm_max: float, points: int) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    _progress("Campbell diagram")
    rpm = np.linspace(0.0, rpm_max, max(points, 2))
    diagram = jg.campbell(system, rpm * np.pi / 30.0)
    # The mesh strain-energy share a mode needs to count as a resonance: speed_sweep's default.
    threshold = inspect.signature(jg.speed_sweep).parameters["min_mesh_energy"].default
    print(f"Natural frequencies (Hz) against input speed, carrier frame, 0-{rpm_max:g} rpm")
    print(f"{'mode':>5} {'kind':>14} {'at rest':>9} {'at max':>9} {'sun mesh':>9} {'ring mesh':>10}")
    for j, kind in enumerate(diagram.kinds):
        f, e_s, e_r = diagram.frequencies[:, j], diagram.sun_mesh_energy[0, j], diagram.ring_mesh_energy[0, j]
        print(f"{j:5d} {kind:>14} {f[0]:9.1f} {f[-1]:9.1f} {e_s:9.1%} {e_r:10.1%}")
    crossings = []
    for c in diagram.crossings():
        if c.excitable and c.mesh_energy >= threshold:
            print(
                f"crossing: {c.line} x{c.harmonic} meets mode {c.mode} ({c.kind}, {c.frequency:.1f} Hz, "
                f"{c.mesh_energy:.0%} mesh energy) at {c.speed_rpm:.1f} rpm"
            )
            crossings.append(
                {
                    "line": c.line,
                    "harmonic": int(c.harmonic),
                    "mode": int(c.mode),
                    "kind": c.kind,
                    "frequency_Hz": float(c.frequency),
                    "speed_rpm": float(c.speed_rpm),
                    "mesh_energy": float(c.mesh_energy),
                }
            )
    header = ["rpm", *(f"mode_{j}_{k}_Hz" for j, k in enumerate(diagram.kinds)), "mesh_Hz"]
    out.csv(
        "campbell.csv",
        header,
        (np.r_[rpm[i], diagram.frequencies[i], diagram.mesh_frequency[i]] for i in range(rpm.size)),
    )
    out.figure(plots.plot_campbell(diagram), "campbell.png")
    return {
        "speed_rpm": rpm.tolist(),
        "kinds": list(diagram.kinds),
        "frequencies_Hz": _floats(diagram.frequencies),
        "crossings": crossings,
    }


def _speed(system, out: _Output, rpm_range: tuple[float, float], points: int) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear import plots

    _progress(f"speed sweep, {points} speeds")
    rpm = np.linspace(rpm_range[0], rpm_range[1], points)
    result = jg.speed_sweep(system, rpm * np.pi / 30.0)
    print("Load-sharing coefficients and dynamic factors (periodic steady state) against input speed")
    print(result.format())
    result.table.to_csv(out.path("speed_sweep.csv"))
    out.figure(plots.plot_speed_sweep(result), "speed_sweep.png")
    data = {name: _floats(result.column(name)) for name in jg.SPEED_OUTPUTS}
    return {"speed_rpm": rpm.tolist(), **data, "near_resonance": [bool(v) for v in result.near_resonance]}


def _optimise(system, out: _Output, args) -> dict:
    import numpy as np

    import jaxgear as jg
    from jaxgear._system.ranges import sleeve_range

    lo, hi = sleeve_range(system) if args.bounds is None else (_mm_to_m(b) for b in args.bounds)
    k_min = None
    if args.min_stiffness_at is not None:
        k_min = float(jg.ring_mesh_stiffness(system, "sleeve_thickness", _mm_to_m(args.min_stiffness_at)))
    _progress(f"optimise the sleeve thickness in [{lo * 1e3:g}, {hi * 1e3:g}] mm, {args.steps} steps")
    method = jg.Periodic(steps_per_period=args.steps_per_period, saves_per_period=args.saves_per_period)
    res = jg.optimise(system, bounds=(lo, hi), min_stiffness=k_min, steps=args.steps, method=method)
    assert isinstance(res, jg.DesignResult)  # the one-variable form
    if not bool(res.status == jg.STATUS.successful):
        raise _SolveFailed(f"a solve in the optimisation failed: {jg.STATUS[res.status]}")
    print("Sleeve design (optax Adam on a sigmoid-bounded thickness; objective: internal coefficient)")
    print(
        f"optimum t = {res.value * 1e3:.3f} mm: internal {res.objective:.5f}, ring mesh {res.stiffness / 1e9:.4f}e9 N/m"
    )
    if k_min is not None:
        print(
            f"limit {k_min / 1e9:.4f}e9 N/m (a {args.min_stiffness_at:g} mm sleeve), violation {res.violation:.2e}"
        )
    else:
        print("no stiffness limit: nothing but the bounds opposes a thinner sleeve")
    out.csv(
        "optimise_history.csv",
        ["step", "sleeve_thickness_mm", "objective"],
        zip(np.arange(len(res.history_value)), np.asarray(res.history_value) * 1e3, res.history_objective),
    )
    return {
        "sleeve_thickness_mm": res.value * 1e3,
        "internal": res.objective,
        "ring_mesh_stiffness_N_per_m": res.stiffness,
        "min_stiffness_N_per_m": None if k_min is None else k_min,
        "violation": res.violation,
        "history_sleeve_thickness_mm": (np.asarray(res.history_value) * 1e3).tolist(),
        "history_objective": _floats(res.history_objective),
    }


def _variables(specs: list[str], system) -> dict:
    from jaxgear._io.overrides import parameter_value
    from jaxgear._system.ranges import sleeve_range

    if not specs:  # the sleeve's thickness over its default range and its height over 40-100 mm
        return {"sleeve_thickness": sleeve_range(system), "sleeve_height": (40e-3, 100e-3)}
    variables = {}
    for spec in specs:
        key, sep, span = spec.partition("=")
        lo, sep2, hi = span.partition(":")
        if not (sep and sep2):
            raise ValueError(
                f"--vary {spec!r} is invalid: it must be NAME=MIN:MAX with NAME a parameter of "
                "jaxgear.PARAMETERS, in SI or with a unit suffix, e.g. sleeve_thickness_mm=3:18"
            )
        name, lower = parameter_value(key.strip(), lo, "--vary")
        _, upper = parameter_value(key.strip(), hi, "--vary")
        variables[name] = (lower, upper)
    return variables


def _design_problem(system, args):
    # The objective and the limits of the `design` command as jaxgear terms.
    import jax

    import jaxgear as jg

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
        tolerances = tuple(_tolerances(args.tolerance))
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
        k_min = float(jg.ring_mesh_stiffness(system, "sleeve_thickness", _mm_to_m(args.min_stiffness_at)))
        constraints.append(jg.Limit(jg.RingMeshStiffness(), lower=k_min))
    return objective, constraints


def _design_summary(design) -> dict:
    return {
        "status": design.status,
        "message": design.message,
        "values_SI": dict(zip(design.params, _floats(design.values))),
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


def _design(system, out: _Output, args) -> dict:
    import jaxgear as jg
    from jaxgear import plots

    variables = _variables(args.vary, system)
    objective, constraints = _design_problem(system, args)
    if args.front is not None and args.front < 3:
        raise ValueError(f"--front {args.front} is invalid: a front needs >= 3 points")
    if args.front is not None and args.objective == "sleeve_mass":
        raise ValueError(
            "--front is invalid with --objective sleeve_mass: the front is against the sleeve mass"
        )
    if args.starts < 1 or args.max_evaluations < 1:
        raise ValueError(
            f"--starts {args.starts} --max-evaluations {args.max_evaluations} is invalid: both must be >= 1"
        )
    method = jg.Periodic(steps_per_period=args.steps_per_period, saves_per_period=args.saves_per_period)
    starts, evaluations = args.starts, args.max_evaluations
    names = ", ".join(f"{p} in [{lo:g}, {hi:g}]" for p, (lo, hi) in variables.items())
    _progress(f"design: minimise {objective.name} over {names} (SI), {len(constraints)} limit(s)")
    design = jg.optimise(
        system,
        variables=variables,
        objective=objective,
        constraints=constraints,
        starts=starts,
        max_evaluations=evaluations,
        method=method,
    )
    assert isinstance(design, jg.ConstrainedDesign)
    print(f"Constrained design (augmented Lagrangian, optax L-BFGS inside; objective: {objective.name})")
    print(design.summary())
    params = list(design.params)
    out.csv("design_history.csv", [*params, "objective", "largest_residual"], design.history)
    result = _design_summary(design)
    if design.status != "converged":
        raise _SolveFailed(f"the design did not converge: {design.status} ({design.message})")
    if args.front is not None:
        _progress(f"design: the front of {objective.name} against the sleeve mass, {args.front} points")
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
                [*map(float, v), float(a), float(b), float(e), float(s == "converged")]
                for v, a, b, e, s in zip(front.values, front.first, front.second, front.epsilon, front.status)
            ],
        )
        out.figure(plots.plot_pareto(front, ylabel="sleeve mass (kg)"), "pareto_front.png")
        result["front"] = {
            "objectives": list(front.objectives),
            "first": _floats(front.first),
            "second_kg": _floats(front.second),
            "epsilon_kg": _floats(front.epsilon),
            "values_SI": [_floats(v) for v in front.values],
            "status": list(front.status),
            "evaluations": int(front.evaluations),
        }
    return result


def _tolerances(specs: list[str]):
    import jaxgear as jg

    if not specs:
        specs = ["pin_tangential_um=uniform:20", "pin_radial_um=uniform:20"]
    tolerances = []
    for spec in specs:
        key, sep, rest = spec.partition("=")
        dist, sep2, width = rest.partition(":")
        field, _, unit = key.rpartition("_")
        scale = {"um": 1e-6, "deg": math.pi / 180.0}.get(unit)
        if not (sep and sep2) or scale is None or dist not in ("uniform", "normal"):
            raise ValueError(
                f"--tolerance {spec!r} is invalid: it must be FIELD_UNIT=DIST:WIDTH with UNIT um or deg and "
                "DIST uniform or normal, e.g. pin_tangential_um=uniform:20"
            )
        try:
            w = float(width) * scale
        except ValueError:
            raise ValueError(
                f"--tolerance {spec!r} is invalid: the width {width!r} is not a number"
            ) from None
        tolerances.append(jg.Tolerance(field, dist, w))
    return tolerances


def _tolerance(system, out: _Output, args) -> dict:
    import jax

    import jaxgear as jg

    tolerances = _tolerances(args.tolerance)
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} is invalid: it must be >= 1")
    _progress(f"tolerance study, {args.samples} samples")
    study = jg.tolerance_study(
        system,
        tolerances,
        args.samples,
        jax.random.key(args.seed),
        method=jg.Periodic(steps_per_period=args.steps_per_period, saves_per_period=args.saves_per_period),
        progress=True,
    )
    print("Load-sharing coefficients over the tolerances (Monte Carlo)")
    print(study.summary())
    print(f"{study.n_ok} of {args.samples} samples solved, in {study.elapsed:.1f} s")
    out.csv("tolerance_samples.csv", list(study.outputs), study.samples)
    return {
        "tolerances": [
            {"field": t.field, "distribution": t.distribution, "width_SI": t.width} for t in tolerances
        ],
        "outputs": list(study.outputs),
        **{
            name: _floats(getattr(study, name))
            for name in ("mean", "std", "p95", "p99", "max", "standard_error")
        },
        "n_ok": study.n_ok,
        "samples": args.samples,
    }


# --------------------------------------------------------------------------- the command line


# The options each command takes beside the general ones (_GENERAL): a command lists only what
# it uses.
_GENERAL = ("--design", "--set", "--json", "--out", "--sleeve-thickness", "--ring-model", "--no-cache")
_SOLVER = ("--steps-per-period", "--saves-per-period")
_TAKES: dict[str, tuple[str, ...]] = {
    "paper": ("--n",),
    "run": ("--n",),
    "stiffness": ("--n",),
    "ring": ("--n",),
    "modes": (),
    "simulate": (),
    "sensitivity": (),
    "sweep": ("--points", *_SOLVER),
    "campbell": ("--rpm", "--points"),
    "speed": ("--rpm", "--points"),
    "optimise": ("--bounds", "--min-stiffness-at", "--steps", *_SOLVER),
    "tolerance": ("--tolerance", "--samples", "--seed", *_SOLVER),
    "design": (
        "--vary",
        "--objective",
        "--robust",
        "--robust-samples",
        "--tolerance",
        "--seed",
        "--sleeve-stress-max",
        "--rim-stress-max",
        "--deflection-max",
        "--min-stiffness-at",
        "--front",
        "--starts",
        "--max-evaluations",
        *_SOLVER,
    ),
}
# What `jaxgear` with no command (the paper's case) takes, before or after a command's name.
_TOP = (*_GENERAL, *_TAKES["paper"])


def _options(flags: tuple[str, ...], top: bool) -> argparse.ArgumentParser:
    # The options `flags`. A subcommand's copy of an option the top level has too gets no default of
    # its own (SUPPRESS), so `jaxgear --json modes` keeps its --json.
    common = argparse.ArgumentParser(add_help=False)

    def d(value):
        return value if top or flag not in _TOP else argparse.SUPPRESS

    flag = "--design"
    if flag in flags:
        common.add_argument(
            "--design", metavar="FILE", default=d(None), help="a TOML design file (default: the paper preset)"
        )
    flag = "--set"
    if flag in flags:
        common.add_argument(
            "--set",
            metavar="KEY=VALUE",
            action="append",
            default=d([]),
            help="override a design value in file units, e.g. --set sleeve_thickness_mm=9 or "
            "--set sun.mass_kg=10 (repeatable; keys in docs/design_files.md)",
        )
    flag = "--json"
    if flag in flags:
        common.add_argument(
            "--json",
            action="store_true",
            default=d(False),
            help="print the results as JSON on stdout, nothing else",
        )
    flag = "--out"
    if flag in flags:
        common.add_argument(
            "--out", default=d("jaxgear-out"), help="folder for figures and CSV (default: jaxgear-out)"
        )
    flag = "--n"
    if flag in flags:
        common.add_argument(
            "--n", type=int, default=d(400), help="grid points per mesh cycle (stiffness, ring)"
        )
    flag = "--sleeve-thickness"
    if flag in flags:
        common.add_argument("--sleeve-thickness", type=float, default=d(None), help="sleeve thickness in mm")
    flag = "--ring-model"
    if flag in flags:
        common.add_argument(
            "--ring-model",
            choices=("solid", "paper"),
            default=d(None),
            help="the flexible ring's model: 'solid' (the preset's; rim, sleeve and bolted flange as a solid of "
            "revolution, validated against the 3-D finite-element reference) or 'paper' (the paper's in-plane "
            "rings)",
        )
    flag = "--rpm"
    if flag in flags:
        common.add_argument(
            "--rpm",
            type=float,
            nargs=2,
            default=d((300.0, 3000.0)),
            metavar=("MIN", "MAX"),
            help="input-speed range in rpm (speed; campbell: from 0 to MAX)",
        )
    flag = "--points"
    if flag in flags:
        common.add_argument(
            "--points", type=int, default=d(16), help="designs or speeds (sweep, speed, campbell)"
        )
    flag = "--steps-per-period"
    if flag in flags:
        common.add_argument(
            "--steps-per-period", type=int, default=d(128), help="solver steps per mesh period"
        )
    flag = "--saves-per-period"
    if flag in flags:
        common.add_argument(
            "--saves-per-period", type=int, default=d(64), help="saved points per mesh period"
        )
    flag = "--bounds"
    if flag in flags:
        common.add_argument(
            "--bounds",
            type=float,
            nargs=2,
            default=d(None),
            metavar=("MIN", "MAX"),
            help="sleeve-thickness bounds in mm (default: 3-18 mm, up to the stage's rim thickness)",
        )
    flag = "--min-stiffness-at"
    if flag in flags:
        common.add_argument(
            "--min-stiffness-at",
            type=float,
            default=d(None),
            metavar="T",
            help="optimise, design: keep the ring-mesh stiffness at least that of a T mm sleeve (default: no limit)",
        )
    flag = "--steps"
    if flag in flags:
        common.add_argument("--steps", type=int, default=d(25), help="optimiser steps (optimise)")
    flag = "--tolerance"
    if flag in flags:
        common.add_argument(
            "--tolerance",
            action="append",
            default=d([]),
            metavar="FIELD_UNIT=DIST:WIDTH",
            help="a tolerance of an error field, e.g. pin_tangential_um=uniform:20 (half width) or "
            "ring_mesh_error_um=normal:2 (standard deviation); units um or deg; repeatable (tolerance; "
            "default: both pin-hole errors uniform within 20 um)",
        )
    flag = "--samples"
    if flag in flags:
        common.add_argument("--samples", type=int, default=d(256), help="Monte Carlo samples (tolerance)")
    flag = "--vary"
    if flag in flags:
        common.add_argument(
            "--vary",
            action="append",
            default=d([]),
            metavar="NAME=MIN:MAX",
            help="design: a variable and its bounds, a parameter name in SI or with a unit suffix, e.g. "
            "sleeve_thickness_mm=3:18 (repeatable; default: the sleeve thickness over 3-18 mm, up to the rim's "
            "thickness, and sleeve_height_mm=40:100)",
        )
    flag = "--objective"
    if flag in flags:
        common.add_argument(
            "--objective",
            default=d("internal"),
            help="design: the coefficient to minimise (internal, external, mean_based_internal, ...; default "
            "internal) or sleeve_mass",
        )
    flag = "--robust"
    if flag in flags:
        common.add_argument(
            "--robust",
            type=float,
            default=d(None),
            metavar="Q",
            help="design: minimise the Q quantile (e.g. 0.95) of the coefficient over the --tolerance "
            "distribution, --robust-samples draws per evaluation (default: the nominal coefficient)",
        )
    flag = "--robust-samples"
    if flag in flags:
        common.add_argument(
            "--robust-samples",
            type=int,
            default=d(8),
            help="design: draws per evaluation of --robust (default 8)",
        )
    flag = "--sleeve-stress-max"
    if flag in flags:
        common.add_argument(
            "--sleeve-stress-max",
            type=float,
            default=d(None),
            metavar="MPA",
            help="design: sleeve stress limit (MPa)",
        )
    flag = "--rim-stress-max"
    if flag in flags:
        common.add_argument(
            "--rim-stress-max",
            type=float,
            default=d(None),
            metavar="MPA",
            help="design: rim stress limit (MPa)",
        )
    flag = "--deflection-max"
    if flag in flags:
        common.add_argument(
            "--deflection-max",
            type=float,
            default=d(None),
            metavar="UM",
            help="design: ring deflection limit along the line of action (um, nominal mesh force)",
        )
    flag = "--front"
    if flag in flags:
        common.add_argument(
            "--front",
            type=int,
            default=d(None),
            metavar="N",
            help="design: also the Pareto front of the objective against the sleeve mass, N >= 3 points",
        )
    flag = "--starts"
    if flag in flags:
        common.add_argument(
            "--starts", type=int, default=d(1), help="design: start points of each solve (the best is kept)"
        )
    flag = "--max-evaluations"
    if flag in flags:
        common.add_argument(
            "--max-evaluations", type=int, default=d(120), help="design: evaluations allowed per solve"
        )
    flag = "--seed"
    if flag in flags:
        common.add_argument("--seed", type=int, default=d(0), help="random seed (tolerance)")
    flag = "--no-cache"
    if flag in flags:
        common.add_argument(
            "--no-cache",
            action="store_true",
            default=d(False),
            help="do not use JAX's persistent compilation cache (default: on, in the user cache directory; "
            "JAXGEAR_NO_CACHE=1 turns it off too)",
        )
    return common


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxgear",
        description=(__doc__ or "jaxgear").split("\n\n")[0] + " Units: as in each key's name; SI elsewhere.",
        parents=[_options(_TOP, top=True)],
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, text in _COMMANDS.items():
        options = _options((*_GENERAL, *_TAKES[name]), top=False)
        p = sub.add_parser(name, parents=[options], help=text, description=text)
        if name == "run":
            p.add_argument("file", metavar="FILE", help="the design file")
    return parser


def _system(args):
    import jaxgear as jg

    overrides = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set {item!r} is invalid: it must be KEY=VALUE, e.g. sleeve_thickness_mm=9")
        overrides[key.strip()] = value.strip()
    if args.sleeve_thickness is not None:
        overrides["sleeve_thickness_mm"] = repr(args.sleeve_thickness)
    if args.ring_model is not None:
        overrides["ring_structure.model"] = json.dumps(args.ring_model)
    design = args.file if args.command == "run" else args.design
    if design is not None:
        return jg.load_design(design, overrides)
    return jg.override_design(jg.paper_system(), overrides)


def _run_command(args, out: _Output) -> dict:
    import jaxgear as jg

    system = _system(args)
    command = args.command
    result: dict = {"command": command}
    lumped = isinstance(system, jg.LumpedStage)
    result["inputs"] = json.loads(json.dumps(_document(system), default=float))
    if lumped and command not in ("run", "modes"):
        raise ValueError(f'{command}: a lumped design (kind = "lumped") has modes only; use run or modes')
    if command == "paper" and (args.design is not None or args.set):
        raise ValueError("paper: the paper's table runs on the paper preset only; use run FILE for a design")
    if command in ("paper", "stiffness", "run") and not lumped:
        result["stiffness"] = _stiffness(system, out, args.n)
    if command in ("paper", "ring"):
        result["ring"] = _sleeve(system, out, args.n)
    if command in ("paper", "ring", "run") and not lumped:
        result["budget"] = _budget(system, out)
    if command in ("run", "modes"):
        result["modes"] = _modes(system, out)
    if command in ("run", "simulate") and not lumped:
        result["load_sharing"] = _load_sharing(system, out)
    if command == "paper" and isinstance(system, jg.PlanetarySystem):
        result["table_ii"] = _paper(out, system.ring_structure.model)
    if command == "sensitivity":
        result["sensitivity"] = _sensitivity(system)
    if command == "sweep":
        result["sweep"] = _sweep(system, out, args.points, args.steps_per_period, args.saves_per_period)
        if any(s != 0 for s in result["sweep"]["status"]):
            print("some designs failed: their status codes are in the table", file=sys.stderr)
    if command == "optimise":
        result["optimise"] = _optimise(system, out, args)
    if command == "tolerance":
        result["tolerance"] = _tolerance(system, out, args)
    if command == "design":
        result["design"] = _design(system, out, args)
    if command in ("campbell", "speed"):
        lo, hi = args.rpm
        if not (0.0 < lo < hi) or args.points < 2:
            raise ValueError(
                f"--rpm {lo:g} {hi:g} --points {args.points} is invalid: need 0 < MIN < MAX and >= 2 points"
            )
        if command == "campbell":
            result["campbell"] = _campbell(system, out, hi, args.points)
        else:
            result["speed"] = _speed(system, out, (lo, hi), args.points)
    return result


def _document(system) -> dict:
    from jaxgear import design_to_toml

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    return tomllib.loads(design_to_toml(system))


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    args.command = args.command or "paper"
    _setup(cache=not args.no_cache)
    out = _Output(pathlib.Path(args.out))
    # With --json the reports go to stderr and stdout holds the JSON alone.
    report = contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext()
    try:
        with report:
            result = _run_command(args, out)
    except _SolveFailed as e:
        out.discard()
        print(f"error: {e}", file=sys.stderr)
        return 1
    except ValueError as e:
        out.discard()
        print("error: " + " ".join(str(e).split()), file=sys.stderr)
        return 2
    except BaseException:
        out.discard()
        raise
    written = out.commit()
    result["files"] = written
    if args.json:
        print(json.dumps(result, indent=1, allow_nan=True))
    elif written:
        print(f"\nsaved {', '.join(written)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
