"""Single-tooth compliance: the energy method against the 2-D finite-element tooth (`jaxgear.fe`).

External teeth z = 20, 48, 100 (m 3.5 mm, ISO 53 profile C rack, bore r_f / 2) and the paper's
ring tooth (z = 162, pinion-type cutter of 28 teeth, rim 21 mm, clamped at its outer radius),
each loaded at five points of its active flank (0.1 ... 0.9 of the roll length from the form
circle to the tip). FE: plane strain, quadratic triangles on three meshes (tooth size m/9,
m/13.5, m/20); the finest is the reference and the spread of the three its uncertainty (the
Delaunay point sets differ from mesh to mesh, so the sequence is not monotone at the 0.3 %
level and no extrapolation is made); the displacement of the point where the force's line
crosses the tooth's centre line (`jaxgear.fe.tooth_compliance`).
PE: `jaxgear.tooth_compliances(..., ToothModel("generated", "strain"), at="axis")`, the same
point; for the ring `ToothModel("generated", "strain", ring_root="rim")`, its root on the rim
held at the rim's outer radius as in the FE (`pe_axis_no_root_m_per_N`: without that term). Each gear once more with its loaded tooth made rigid (`rigid_tooth=True`): that solve is
the body's (or the ring's rim's) share, the difference the tooth's own compliance on its body,
to set beside the energy method's foundation and beam terms. docs/validation.md N.

    .venv/bin/python benchmarks/tooth_fe.py --json benchmarks/tooth_fe.json
"""

import argparse
import json
import math
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import jaxgear as jg  # noqa: E402
from jaxgear import fe  # noqa: E402

M = 3.5e-3
ALPHA = math.radians(20.0)
SIZES = (1 / 9, 1 / 13.5, 1 / 20)  # tooth mesh sizes, in modules
FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.9)
STRAIN = jg.ToothModel("generated", "strain")
RIM_ROOT = jg.ToothModel("generated", "strain", ring_root="rim")


def model_for(gear):
    """The PE tooth the FE gear represents: the ring's rim is held at its outer radius in both."""
    return RIM_ROOT if gear.internal else STRAIN


def gears():
    out = {}
    for z in (20, 48, 100):
        rf = M * z / 2 - 1.25 * M
        out[f"external z={z}"] = jg.SpurGear(
            z,
            module=M,
            pressure_angle=ALPHA,
            face_width=88e-3,
            rim_radius=rf / 2,
            fillet_radius_coefficient=0.25,
        )
    out["ring z=162"] = jg.paper_system().gears.ring
    return out


def load_radii(gear):
    rb, r_form, r_tip = float(gear.base_radius), float(gear.form_radius), float(gear.tip_radius)
    l_form, l_tip = math.sqrt(r_form**2 - rb**2), math.sqrt(r_tip**2 - rb**2)
    return np.array([math.hypot(rb, l_form + f * (l_tip - l_form)) for f in FRACTIONS])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the results here")
    parser.add_argument("--only", nargs="*", help="names of the gears to run (default: all)")
    args = parser.parse_args()
    mat = jg.steel()
    results = []
    for name, gear in gears().items():
        if args.only and name not in args.only:
            continue
        radii = load_radii(gear)
        runs = []
        for s in SIZES:
            t0 = time.perf_counter()
            runs.append(fe.tooth_compliance(gear, mat, radii, s * M))
            print(
                f"{name}: size m/{1 / s:.3g}: {runs[-1].n_dofs} unknowns, min angle "
                f"{runs[-1].min_angle_deg:.1f} deg, {time.perf_counter() - t0:.1f} s",
                flush=True,
            )
        c = np.array([r.compliance for r in runs])
        best = c[-1]
        spread = (c.max(axis=0) - c.min(axis=0)) / best
        rigid = fe.tooth_compliance(gear, mat, radii, SIZES[-1] * M, rigid_tooth=True).compliance
        model = model_for(gear)
        parts = [jg.tooth_compliances(gear, mat, r, 16, model, at="axis") for r in radii]
        pe_beam = np.array([float(p["bending"] + p["shear"] + p["axial"]) for p in parts])
        pe_foundation = np.array([float(p["foundation"]) for p in parts])
        pe_axis = np.array(
            [
                sum(float(v) for v in jg.tooth_compliances(gear, mat, r, 16, model, at="axis").values())
                for r in radii
            ]
        )
        pe_contact = np.array(
            [sum(float(v) for v in jg.tooth_compliances(gear, mat, r, 16, model).values()) for r in radii]
        )
        row = {
            "gear": name,
            "contact_radius_mm": (radii * 1e3).tolist(),
            "fe_m_per_N": c.tolist(),
            "fe_spread": spread.tolist(),
            "fe_rigid_tooth_m_per_N": rigid.tolist(),
            "pe_beam_m_per_N": pe_beam.tolist(),
            "pe_foundation_m_per_N": pe_foundation.tolist(),
            "pe_beam_over_fe_tooth": (pe_beam / (best - rigid)).tolist(),
            "pe_axis_m_per_N": pe_axis.tolist(),
            "pe_contact_m_per_N": pe_contact.tolist(),
            "pe_over_fe": (pe_axis / best).tolist(),
            "n_dofs": [r.n_dofs for r in runs],
        }
        if gear.internal:
            row["pe_axis_no_root_m_per_N"] = (pe_axis - pe_foundation).tolist()
        results.append(row)
        for i, r in enumerate(radii):
            print(
                f"  r = {r * 1e3:8.3f} mm: FE {best[i] * 1e10:.4f} (spread {spread[i]:.2%}), "
                f"PE {pe_axis[i] * 1e10:.4f} x1e-10 m/N, PE/FE {pe_axis[i] / best[i]:.3f}; "
                f"tooth on its body: FE {(best[i] - rigid[i]) * 1e10:.4f}, PE beam/FE "
                f"{pe_beam[i] / (best[i] - rigid[i]):.3f}; body: FE {rigid[i] * 1e10:.4f}, PE foundation "
                f"{pe_foundation[i] * 1e10:.4f}"
            )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"sizes_in_modules": SIZES, "fractions": FRACTIONS, "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
