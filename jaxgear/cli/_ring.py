"""`ring`: the ring mesh against sleeve thickness (Fig. 7) and the compliance budget."""

import numpy as np

import jaxgear as jg
from jaxgear import plots

from ._common import Output, as_floats, progress_line, to_host, to_mm


def sleeve_report(system, out: Output, n: int) -> dict:

    progress_line("ring-planet mesh against sleeve thickness")
    study = to_host(jg.sleeve_study(system, n=n))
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
        zip([to_mm(t) for t in study.thickness], study.k_fr, study.mean),
    )
    return {
        "sleeve_thickness_mm": [to_mm(t) for t in study.thickness],
        "k_fr_N_per_m": as_floats(study.k_fr),
        "mean_ring_mesh_N_per_m": as_floats(study.mean),
        "rigid_sleeve_mean_N_per_m": float(study.rim_only_mean),
        "rigid_ring_mean_N_per_m": float(study.rigid_mean),
    }


def budget_report(system, out: Output) -> dict:

    budget = to_host(jg.compliance_budget(system))
    t_mm = to_mm(system.ring_structure.sleeve_thickness)
    print(
        f"\nCompliance budget of a planet's load path (t = {t_mm:g} mm; per unit mesh force, "
        "referred to the mesh lines)"
    )
    print(f"{'part':<18}{'compliance (1e-9 m/N)':>23}{'share':>8}")
    for name, c, share in zip(budget.parts, budget.compliance, budget.share):
        print(f"{name.replace('_', ' '):<18}{float(c) * 1e9:23.3f}{float(share):8.1%}")
    print(f"{'total':<18}{float(budget.total) * 1e9:23.3f}")
    if system.ring_structure.model.name == "paper":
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
        "compliance_m_per_N": as_floats(budget.compliance),
        "share": as_floats(budget.share),
        "total_m_per_N": float(budget.total),
    }
