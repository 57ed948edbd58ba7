"""The paper's Table II and Fig. 7 with both ring models, beside the paper's numbers.

For the default solid ring model and for the paper's in-plane two-ring model:
Table II (`jaxgear.paper_table`: planet 1's tangential pin-hole error fitted to
the paper's t = 6 mm internal coefficient, the other three numbers predicted),
and Fig. 7's data (`jaxgear.sleeve_study`: K_fr and the cycle-mean ring-mesh
stiffness for t = 3...18 mm, mesh point mid-way between bolts).

    .venv/bin/python benchmarks/paper_results.py --json benchmarks/paper_results.json \\
        --figure benchmarks/paper_fig7.png

A few minutes on two CPU cores.
"""

import argparse
import functools
import json
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import jaxgear  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    parser.add_argument("--figure", default=None, help="Fig. 7 with both ring models (PNG)")
    args = parser.parse_args()
    out = {"machine": "2-core CPU", "models": {}}
    for model in ("solid", "paper"):
        factory = functools.partial(jaxgear.paper_system, ring_model=model)
        start = time.perf_counter()
        table = jaxgear.paper_table(factory)
        study = jaxgear.sleeve_study(factory(), n=200)
        seconds = time.perf_counter() - start
        print(f"ring model: {model} ({seconds:.0f} s)")
        print(table.format())
        print(f"{'t (mm)':>7}{'K_fr (GN/m)':>13}{'mean k_rp (GN/m)':>18}")
        for t, k, m in zip(study.thickness, study.k_fr, study.mean):
            print(f"{float(t) * 1e3:7.0f}{float(k) / 1e9:13.4f}{float(m) / 1e9:18.4f}")
        print(
            f"rigid ring mean {float(study.rigid_mean) / 1e9:.4f}, rigid sleeve {float(study.rim_only_mean) / 1e9:.4f}"
        )
        out["models"][model] = {
            "table_ii": {
                "thickness_mm": [float(t) * 1e3 for t in table.thickness],
                "external": table.external.tolist(),
                "internal": table.internal.tolist(),
                "mean_based_external": table.mean_based_external.tolist(),
                "mean_based_internal": table.mean_based_internal.tolist(),
                "paper_external": table.paper_external.tolist(),
                "paper_internal": table.paper_internal.tolist(),
                "fitted_pin_error_m": table.fitted_pin_error,
                "fit_residual": table.fit_residual,
            },
            "fig_7": {
                "thickness_mm": (np.asarray(study.thickness) * 1e3).tolist(),
                "k_fr": np.asarray(study.k_fr).tolist(),
                "mean_ring_mesh": np.asarray(study.mean).tolist(),
                "min_ring_mesh": np.asarray(study.stiffness).min(axis=1).tolist(),
                "max_ring_mesh": np.asarray(study.stiffness).max(axis=1).tolist(),
                "rigid_ring_mean": float(study.rigid_mean),
                "rigid_sleeve_mean": float(study.rim_only_mean),
            },
            "seconds": seconds,
        }
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for model, style in (("solid", "-o"), ("paper", "--s")):
            f7 = out["models"][model]["fig_7"]
            t = f7["thickness_mm"]
            ax.plot(t, np.array(f7["mean_ring_mesh"]) / 1e9, style, label=f"mean k_rp, {model} ring model")
            ax.fill_between(
                t, np.array(f7["min_ring_mesh"]) / 1e9, np.array(f7["max_ring_mesh"]) / 1e9, alpha=0.15
            )
        ax.axhline(
            out["models"]["solid"]["fig_7"]["rigid_ring_mean"] / 1e9, color="k", lw=0.8, label="rigid ring"
        )
        ax.set_xlabel("sleeve thickness t (mm)")
        ax.set_ylabel("ring-planet mesh stiffness (GN/m)")
        ax.set_title(
            "Paper Fig. 7: ring mesh against sleeve thickness (band: min-max over a cycle)", fontsize=9
        )
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    main()
