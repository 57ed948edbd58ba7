"""`sensitivity`, `sweep`, `tolerance`: derivatives and batched studies."""

import math

import jax
import numpy as np

import jaxgear as jg
from jaxgear import plots
from jaxgear._system.ranges import sleeve_range

from ._common import Output, as_floats, progress_line, to_mm

SENSITIVITY_PARAMS = (
    "sleeve_thickness",
    "pin_tangential",
    "mesh_damping_ratio",
    "input_speed",
    "input_torque",
)


def sensitivity_report(system) -> dict:

    progress_line("sensitivities (forward-mode AD through the periodic orbit)")
    s = jg.sensitivity(system, list(SENSITIVITY_PARAMS))
    print(
        f"Sensitivity of the load-sharing coefficients (forward-mode AD through the periodic orbit), "
        f"t = {to_mm(system.ring_structure.sleeve_thickness):g} mm"
    )
    print(s.format())
    return {
        "parameters": list(s.params),
        "units": list(s.units),
        "values": as_floats(s.values),
        "outputs": list(s.outputs),
        "derivative": as_floats(s.derivative),
        "elasticity": as_floats(s.elasticity),
    }


def sweep_report(system, out: Output, points: int, steps: int, saves: int) -> dict:

    t = np.linspace(*sleeve_range(system), points)
    progress_line(f"sweep of {points} sleeve thicknesses")
    method = jg.Periodic(steps_per_period=steps, saves_per_period=saves)
    table = jg.sweep(system, {"sleeve_thickness": t}, chunk_size=8, method=method)
    print("Load-sharing coefficients (max-based, periodic steady state) against sleeve thickness")
    print(f"{'t (mm)':>7}{'external':>10}{'internal':>10}{'status':>8}")
    for i in range(len(t)):
        c = table.coefficients[i]
        print(f"{t[i] * 1e3:7.2f}{c[0]:10.5f}{c[1]:10.5f}{int(table.status_codes[i]):8d}")
    table.to_csv(out.path("sweep.csv"))
    table.to_npz(out.path("sweep.npz"))

    out.figure(plots.plot_sweep(table), "sweep.png")
    print(f"{len(t)} designs in {table.elapsed:.1f} s on {table.devices} device(s)")
    return {
        "sleeve_thickness_mm": (t * 1e3).tolist(),
        "external": as_floats(table.coefficients[:, 0]),
        "internal": as_floats(table.coefficients[:, 1]),
        "status": [int(s) for s in table.status_codes],
    }


def parse_tolerances(specs: list[str]):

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


def tolerance_report(system, out: Output, args) -> dict:

    tolerances = parse_tolerances(args.tolerance)
    if args.samples < 1:
        raise ValueError(f"--samples {args.samples} is invalid: it must be >= 1")
    progress_line(f"tolerance study, {args.samples} samples")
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
            name: as_floats(getattr(study, name))
            for name in ("mean", "std", "p95", "p99", "max", "standard_error")
        },
        "n_ok": study.n_ok,
        "samples": args.samples,
    }
