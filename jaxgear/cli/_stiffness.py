"""`stiffness`: both meshes' stiffness over a mesh cycle and the teeth as cut."""

import math

import numpy as np

import jaxgear as jg
from jaxgear import plots

from ._common import Output, progress_line, to_host, to_mm

# --------------------------------------------------------------------------- reports


def stiffness_report(system, out: Output, n: int) -> dict:

    progress_line("mesh stiffness (potential-energy method)")
    mid = math.pi / system.ring_structure.n_bolts
    rows = [
        ("sun", "sun–planet", to_host(jg.mesh_stiffness(system, "sun", n=n))),
        (
            "ring_rigid",
            "ring–planet, rigid ring",
            to_host(jg.mesh_stiffness(system, "ring", n=n, rigid_ring=True)),
        ),
        (
            "ring",
            f"ring–planet, t={to_mm(system.ring_structure.sleeve_thickness):g} mm",
            to_host(jg.mesh_stiffness(system, "ring", n=n, bolt_angle=mid)),
        ),
    ]
    print("Mesh stiffness (potential-energy method)")
    print(f"{'mesh':<26}{'eps':>7}{'min':>9}{'mean':>9}{'max':>9}   (1e9 N/m)   mean/B (N/(mm·µm))")
    width_mm = to_mm(system.gears.sun.face_width)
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
    result["teeth"] = teeth_report(system, out)
    return result


def teeth_report(system, out: Output) -> dict:
    # The generated tooth of each member: root, form and base circles, undercut; figure and CSV.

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
            f"{name:<8}{to_mm(profile.root_radius):13.3f}{to_mm(profile.form_radius):13.3f}"
            f"{to_mm(profile.base_radius):13.3f}{float(profile.root_half_angle):15.5f}"
        )
        x, y = to_host(profile.xy())
        columns += [
            [to_mm(v) for v in x],
            [to_mm(v) for v in y],
            [float(v) for v in to_host(profile.segment)],
        ]
        header += [f"{name}_x_mm", f"{name}_y_mm", f"{name}_segment"]
    result["model"] = {"profile": model.profile, "plane": model.plane}
    out.figure(plots.plot_tooth_profiles(profiles, labels), "tooth_profiles.png")
    out.csv("tooth_profiles.csv", header, zip(*columns))
    return result
