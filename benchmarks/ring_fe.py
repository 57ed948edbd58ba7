"""The package's ring model against the 3-D finite-element reference (`jaxgear.fe`).

For each sleeve thickness t = 3...18 mm, at a bolt and at mid-span: the FE
line-of-action stiffness K_fr on three meshes refined by 1.5 (its last change
and the Richardson estimate), the package's K_fr (`ring_structural_stiffness`,
for the default solid-of-revolution model and for the paper's in-plane two-ring
model), their ratios to FE, and the peak stresses under the nominal mesh force
of the FE (with their change from the previous mesh) and of the solid model
(`jaxgear.ring_stress`, and its field at the FE's peak points, `jaxgear.ring_stress_at`);
wall time per thickness.

    .venv/bin/python benchmarks/ring_fe.py --json benchmarks/ring_fe.json --figure benchmarks/ring_fe.png

About 30 minutes on two CPU cores (needs the `fe` extra). `--reuse-fe FILE` takes the
FE columns from an earlier JSON and recomputes only the package's (seconds).
"""

import argparse
import dataclasses
import json
import time

import jax

jax.config.update("jax_enable_x64", True)

import equinox as eqx  # noqa: E402
import numpy as np  # noqa: E402

import jaxgear  # noqa: E402
import jaxgear.fe as fe  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--thicknesses", type=float, nargs="+", default=[3, 6, 9, 12, 15, 18], help="mm")
    parser.add_argument("--json", default=None)
    parser.add_argument("--figure", default=None)
    parser.add_argument("--reuse-fe", default=None, help="take the FE columns from this earlier JSON")
    args = parser.parse_args()
    earlier = {}
    if args.reuse_fe:
        with open(args.reuse_fe) as fh:
            earlier = {(r["sleeve_thickness_mm"], r["angle"]): r for r in json.load(fh)["rows"]}
    base = jaxgear.paper_system()
    angles = fe.default_angles(base)
    rows = []
    print(
        f"{'t mm':>5} {'angle':>9} {'FE K (GN/m)':>12} {'last chg':>9} {'order':>6} "
        f"{'solid K':>9} {'solid/FE':>9} {'paper K':>9} {'paper/FE':>9} {'dofs':>8} {'s':>6}"
    )
    for t_mm in args.thicknesses:
        system = jaxgear.replace(base, sleeve_thickness=t_mm * 1e-3)
        start = time.perf_counter()
        if earlier:
            old = [earlier[(t_mm, name)] for name in ("bolt", "mid-span")]
            conv = fe.Convergence(
                fe.REFINEMENTS,
                tuple(old[0]["n_dofs"]),
                np.array([r["fe_stiffness"] for r in old]).T,
                np.array([r["fe_last_change"] for r in old]),
                np.array([r["fe_order"] for r in old]),
                np.array([r["fe_extrapolated"] for r in old]),
            )
            fe_time = old[0]["fe_seconds"]
            at = {k: old[1][k] for k in ("sleeve_stress_at", "rim_stress_at")}
            stress = fe.RingStress(
                old[1]["sleeve_stress_pa"],
                old[1]["rim_stress_pa"],
                at["sleeve_stress_at"],
                at["rim_stress_at"],
                0.0,
            )
            stress = stress._replace(force=float(jaxgear.nominal_mesh_force(system)))
            ratio = [1 + old[1]["sleeve_stress_change"], 1 + old[1]["rim_stress_change"]]
            coarser = fe.RingStress(
                stress.sleeve / ratio[0], stress.rim / ratio[1], (0, 0, 0), (0, 0, 0), 0.0
            )
        else:
            conv = fe.convergence(system, angles)
            fe_time = time.perf_counter() - start
            stress = fe.ring_stress(system, refinement=fe.REFINEMENTS[-1])
            coarser = fe.ring_stress(system, refinement=fe.REFINEMENTS[-2])
        paper_ring = dataclasses.replace(system.ring_structure, model="paper")
        paper_sys = eqx.tree_at(lambda s: s.ring_structure, system, paper_ring)
        paper = np.asarray(jaxgear.ring_structural_stiffness(paper_sys, angles))
        model = np.asarray(jaxgear.ring_structural_stiffness(system, angles))
        ours = jaxgear.ring_stress(system)
        # The solid model's field at the FE's own read-out points (like for like: the FE reads
        # its peaks on its grid, up to a few mm inside the edges the solid model reads on).
        at_fe = np.asarray(jaxgear.ring_stress_at(system, [stress.sleeve_at, stress.rim_at]))
        for j, name in enumerate(["bolt", "mid-span"]):
            k_fe = float(conv.extrapolated[j])
            row = {
                "sleeve_thickness_mm": t_mm,
                "angle": name,
                "angle_rad": float(angles[j]),
                "fe_stiffness": [float(k) for k in conv.stiffness[:, j]],
                "fe_extrapolated": k_fe,
                "fe_last_change": float(conv.last_change[j]),
                "fe_order": float(conv.order[j]),
                "paper_model": float(paper[j]),
                "paper_over_fe": float(paper[j]) / k_fe,
                "solid_model": float(model[j]),
                "solid_over_fe": float(model[j]) / k_fe,
                "solid_sleeve_stress_pa": float(ours.sleeve),
                "solid_rim_stress_pa": float(ours.rim),
                "solid_sleeve_stress_at": [float(x) for x in ours.sleeve_at],
                "solid_rim_stress_at": [float(x) for x in ours.rim_at],
                "solid_sleeve_stress_at_fe_point_pa": float(at_fe[0]),
                "solid_rim_stress_at_fe_point_pa": float(at_fe[1]),
                "n_dofs": list(conv.n_dofs),
                "fe_seconds": fe_time,
                "sleeve_stress_pa": stress.sleeve,
                "rim_stress_pa": stress.rim,
                "sleeve_stress_change": abs(stress.sleeve / coarser.sleeve - 1),
                "rim_stress_change": abs(stress.rim / coarser.rim - 1),
                "sleeve_stress_at": stress.sleeve_at,
                "rim_stress_at": stress.rim_at,
            }
            rows.append(row)
            print(
                f"{t_mm:5.1f} {name:>9} {k_fe / 1e9:12.4f} {row['fe_last_change']:9.2%} {row['fe_order']:6.2f} "
                f"{model[j] / 1e9:9.4f} {row['solid_over_fe']:9.3f} "
                f"{paper[j] / 1e9:9.4f} {row['paper_over_fe']:9.3f} {conv.n_dofs[-1]:8d} {fe_time:6.0f}",
                flush=True,
            )
        print(
            f"      stresses at mid-span, nominal force {stress.force / 1e3:.2f} kN: "
            f"sleeve {stress.sleeve / 1e6:.1f} MPa (last refinement {abs(stress.sleeve / coarser.sleeve - 1):.1%}), "
            f"rim {stress.rim / 1e6:.1f} MPa ({abs(stress.rim / coarser.rim - 1):.1%}); solid model: "
            f"sleeve {float(ours.sleeve) / 1e6:.1f} MPa ({float(ours.sleeve) / stress.sleeve:.3f} of FE), "
            f"rim {float(ours.rim) / 1e6:.1f} MPa ({float(ours.rim) / stress.rim:.3f}); at the FE's points: "
            f"sleeve {at_fe[0] / 1e6:.1f} MPa ({at_fe[0] / stress.sleeve:.3f}), "
            f"rim {at_fe[1] / 1e6:.1f} MPa ({at_fe[1] / stress.rim:.3f})",
            flush=True,
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": "2-core CPU", "rows": rows}, fh, indent=1)
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for name, marker in [("bolt", "o"), ("mid-span", "s")]:
            sel = [r for r in rows if r["angle"] == name]
            t = [r["sleeve_thickness_mm"] for r in sel]
            ax.semilogy(t, [r["fe_extrapolated"] / 1e9 for r in sel], "-" + marker, label=f"3-D FE, {name}")
            ax.semilogy(
                t,
                [r["solid_model"] / 1e9 for r in sel],
                ":" + marker,
                mfc="none",
                label=f"solid model, {name}",
            )
            ax.semilogy(
                t,
                [r["paper_model"] / 1e9 for r in sel],
                "--" + marker,
                mfc="none",
                label=f"paper's in-plane model, {name}",
            )
        ax.set_xlabel("sleeve thickness t (mm)")
        ax.set_ylabel("ring structural stiffness K_fr (GN/m)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    main()
