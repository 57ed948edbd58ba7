"""Mean mesh stiffness of the energy method against ISO 6336-1 c_gamma_alpha, per tooth model.

Three external pairs (48/57 m3.5 b88, 20/40 m4 b40, 30/30 m2 b20) and the paper's ring mesh
(57/162 m3.5 b88, rigid rim), each with the involute carried to the root in plane stress
(`ToothModel("involute", "stress")`, the paper's sources) and the generated tooth (the default
`ToothModel()`, i.e. `("generated", "auto")`: trochoidal fillet, plane strain for faces of 5
modules and more) for ISO 53 profiles A (rho_fP = 0.38 m) and
C (0.25 m), and the generated tooth with the ring tooth's root on its rim held at the rim's
outer radius (`ToothModel(ring_root="rim")`; the external pairs as the generated tooth). Bores r_f / 2 (h_f = 2). ISO: method B, x = 0, solid blanks, C_B = 0.975, internal
gears with z_n2 -> infinity (docs/validation.md B and N).

    .venv/bin/python benchmarks/tooth_iso.py --json benchmarks/tooth_iso.json
"""

import argparse
import json
import math

import jax

jax.config.update("jax_enable_x64", True)

import jaxgear as jg  # noqa: E402
from jaxgear._gears.mesh import cycle_mean, rigid_mesh_stiffness_at  # noqa: E402

ALPHA = math.radians(20.0)
PAIRS = ((48, 57, 3.5e-3, 88e-3), (20, 40, 4e-3, 40e-3), (30, 30, 2e-3, 20e-3))
MODELS = {
    "involute, plane stress": jg.ToothModel("involute", "stress"),
    "generated, auto": jg.ToothModel(),
    # The ring tooth's root on its rim held at the rim's outer radius (external pairs: as above).
    "generated, auto, ring root on its rim": jg.ToothModel(ring_root="rim"),
}


def iso_c_gamma_alpha(z1, z2, eps):
    q = 0.04723 + 0.15551 / z1 + (0.25791 / z2 if z2 else 0.0)
    return (1 / q) * 0.8 * 0.975 * (0.75 * eps + 0.25)


def gear(z, m, b, rho, internal=False, addendum=1.0):
    rf = m * z / 2 + (1.25 * m if internal else -1.25 * m)
    return jg.SpurGear(
        z,
        module=m,
        pressure_angle=ALPHA,
        face_width=b,
        rim_radius=rf + 6 * m if internal else rf / 2,
        internal=internal,
        fillet_radius_coefficient=rho,
        addendum_coefficient=addendum,
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the rows here")
    args = parser.parse_args()
    mat = jg.steel()
    rows = []
    cases = [(z1, z2, m, b, "sun") for z1, z2, m, b in PAIRS] + [(48, 57, 3.5e-3, 88e-3, "ring")]
    for z1, z2, m, b, mesh in cases:
        for rho in (0.38, 0.25):
            if mesh == "ring" and rho == 0.38:
                continue  # profile A: the ring's tip passes the planet's form circle (refused)
            # The pair as one mesh of a stage; the other mesh's gear has a short addendum so the
            # set never interferes (it only completes the set).
            ring = gear(z1 + 2 * z2, m, b, 0.25, True, 0.7 if mesh == "sun" else 1.0)
            gears = jg.PlanetaryGears(gear(z1, m, b, rho), gear(z2, m, b, rho), ring, n_planets=3)
            eps = float(jg.contact_ratio(gears, mesh))
            iso = iso_c_gamma_alpha(z1, z2, eps) if mesh == "sun" else iso_c_gamma_alpha(z2, None, eps)
            row = {
                "pair": f"{z1}/{z2}" if mesh == "sun" else f"{z2}/{z1 + 2 * z2} ring",
                "module_mm": m * 1e3,
                "face_mm": b * 1e3,
                "rho_fP": rho,
                "contact_ratio": eps,
                "iso_N_per_mm_um": iso,
            }
            for name, model in MODELS.items():

                def k_of(phase, model=model, gears=gears, mesh=mesh):
                    return rigid_mesh_stiffness_at(gears, mat, mesh, phase, 16, model)

                k = float(cycle_mean(gears, mesh, k_of, 16)) / (b * 1e3) / 1e6
                row[name] = k / iso
            rows.append(row)
            print(
                f"{row['pair']:>12} rho {rho:.2f}: ISO {iso:6.2f} N/(mm um); "
                + "; ".join(f"{n} {row[n]:.3f}" for n in MODELS)
            )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
