"""`modes`, `simulate`, `campbell`, `speed`: natural modes, the periodic orbit and the operating range."""

import inspect

import numpy as np

import jaxgear as jg
from jaxgear import plots

from ._common import Output, SolveFailed, as_floats, progress_line


def modes_report(system, out: Output) -> dict:

    progress_line("natural modes")
    m = jg.modes(system)
    print("\nNatural frequencies (meshes at their cycle-mean stiffness, carrier at rest)")
    print(f"{'mode':>5} {'kind':>14} {'f (Hz)':>10}")
    for j, (f, kind) in enumerate(zip(m.frequencies, m.kinds)):
        print(f"{j:5d} {kind:>14} {float(f):10.2f}")
    return {"frequencies_Hz": as_floats(m.frequencies), "kinds": list(m.kinds)}


def operating_report(system) -> dict:
    """The operating point's derived values, the modes nearest the mesh harmonics, the ring's response."""
    rpm = float(system.operating.input_speed) * 30.0 / np.pi
    carrier_rpm = float(jg.carrier_speed(system)) * 30.0 / np.pi
    f_mesh = 1.0 / float(jg.mesh_period(system))
    force = float(jg.nominal_mesh_force(system))
    torque = float(system.operating.input_torque)
    freqs = np.asarray(jg.modes(system).frequencies)
    stress = jg.ring_stress(system)
    deflection = float(jg.ring_deflection(system))
    print("\nOperating point")
    print(
        f"input (sun) speed {rpm:.1f} rpm, carrier {carrier_rpm:.2f} rpm (ring fixed), torque {torque:.1f} N m"
    )
    print(
        f"mesh frequency {f_mesh:.1f} Hz; nominal mesh force {force:.1f} N per sun mesh (torque / (N r_b,sun))"
    )
    g = system.gears
    alpha, alpha_w = float(g.sun.pressure_angle), float(g.operating_pressure_angle)
    a_w = float(g.center_distance)
    if alpha_w != alpha:  # shifts that do not cancel: the meshes work elsewhere
        a = float(g.sun.pitch_radius + g.planet.pitch_radius)
        print(
            f"the shifts move the meshes: operating pressure angle {np.degrees(alpha_w):.4f} deg "
            f"(standard {np.degrees(alpha):.4f}), centre distance {a_w * 1e3:.4f} mm (standard {a * 1e3:.4f})"
        )
    nearest = []
    for h in (1, 2, 3):
        j = int(np.argmin(np.abs(freqs - h * f_mesh)))
        gap = freqs[j] / (h * f_mesh) - 1.0
        nearest.append({"harmonic": h, "line_Hz": h * f_mesh, "mode": j, "mode_Hz": float(freqs[j])})
        print(f"  {h}x mesh {h * f_mesh:8.1f} Hz: nearest mode {j} at {freqs[j]:.1f} Hz ({gap:+.1%})")
    print(
        f"ring under one nominal mesh force, mid-way between bolts: deflection {deflection * 1e6:.2f} um; "
        f"peak von Mises stress {float(stress.sleeve) / 1e6:.1f} MPa in the sleeve, "
        f"{float(stress.rim) / 1e6:.1f} MPa in the rim (nominal: no fillet concentration)"
    )
    return {
        "input_speed_rpm": rpm,
        "carrier_speed_rpm": carrier_rpm,
        "input_torque_Nm": torque,
        "mesh_frequency_Hz": f_mesh,
        "nominal_mesh_force_N": force,
        "operating_pressure_angle_deg": float(np.degrees(alpha_w)),
        "center_distance_mm": a_w * 1e3,
        "modes_nearest_mesh_harmonics": nearest,
        "ring_deflection_m": deflection,
        "ring_sleeve_stress_Pa": float(stress.sleeve),
        "ring_rim_stress_Pa": float(stress.rim),
    }


def figure_title(system, what: str, speed: bool = True) -> str:
    """`what` with the design's sleeve thickness, planets, speed (unless swept) and torque (figure titles)."""
    rpm = float(system.operating.input_speed) * 30.0 / np.pi
    t_mm = float(system.ring_structure.sleeve_thickness) * 1e3
    torque = float(system.operating.input_torque)
    at = f"{rpm:.0f} rpm, " if speed else ""
    return f"{what}: {system.n_planets} planets, sleeve t = {t_mm:g} mm, {at}{torque:.0f} N m input"


def load_sharing_report(system, out: Output) -> dict:

    progress_line("periodic steady state (first call compiles: seconds to a minute)")
    ls = jg.load_sharing(system)
    ok = bool(ls.status == jg.STATUS.successful)
    # The coefficients and dynamic factors of both meshes: the names the speed sweep reports.
    result: dict[str, object] = {name: float(getattr(ls, name)) for name in jg.SPEED_OUTPUTS}
    result.update(
        per_planet_external=as_floats(ls.per_planet_external),
        per_planet_internal=as_floats(ls.per_planet_internal),
        message=ls.message,
        successful=ok,
    )
    if not ok:
        raise SolveFailed(f"the load-sharing solve failed: {ls.message}")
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
    out.figure(plots.plot_load_sharing(ls, title=figure_title(system, "Load sharing")), "load_sharing.png")
    planets = sun.shape[1]
    header = ["time_s"] + [f"sun_planet_{n + 1}" for n in range(planets)]
    header += [f"ring_planet_{n + 1}" for n in range(planets)]
    out.csv("load_sharing.csv", header, zip(time_s, *sun.T, *ring.T))
    return result


def campbell_report(system, out: Output, rpm_range: tuple[float, float], points: int, harmonics: int) -> dict:

    progress_line("Campbell diagram")
    rpm_min, rpm_max = rpm_range
    rpm = np.linspace(rpm_min, rpm_max, max(points, 2))
    diagram = jg.campbell(system, rpm * np.pi / 30.0, harmonics=harmonics)
    # The mesh strain-energy share a mode needs to count as a resonance: speed_sweep's default.
    threshold = inspect.signature(jg.speed_sweep).parameters["min_mesh_energy"].default
    print(
        f"Natural frequencies (Hz) against input speed, carrier frame, {rpm_min:g}-{rpm_max:g} rpm; "
        f"mesh harmonics 1-{harmonics}; a crossing counts where the phasing rule lets the line excite "
        f"the mode and it holds >= {threshold:.0%} of its strain energy in the meshes"
    )
    print(f"{'mode':>5} {'kind':>14} {'at MIN':>9} {'at MAX':>9} {'sun mesh':>9} {'ring mesh':>10}")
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
    title = figure_title(system, "Campbell diagram", speed=False)
    out.figure(plots.plot_campbell(diagram, min_mesh_energy=threshold, title=title), "campbell.png")
    return {
        "speed_rpm": rpm.tolist(),
        "kinds": list(diagram.kinds),
        "frequencies_Hz": as_floats(diagram.frequencies),
        "crossings": crossings,
    }


def speed_report(system, out: Output, rpm_range: tuple[float, float], points: int, harmonics: int) -> dict:

    progress_line(f"speed sweep, {points} speeds")
    rpm = np.linspace(rpm_range[0], rpm_range[1], points)
    result = jg.speed_sweep(system, rpm * np.pi / 30.0, harmonics=harmonics)
    print("Load-sharing coefficients and dynamic factors (periodic steady state) against input speed")
    print(result.format())
    result.table.to_csv(out.path("speed_sweep.csv"))
    out.figure(
        plots.plot_speed_sweep(result, title=figure_title(system, "Speed sweep", speed=False)),
        "speed_sweep.png",
    )
    data = {name: as_floats(result.column(name)) for name in jg.SPEED_OUTPUTS}
    return {"speed_rpm": rpm.tolist(), **data, "near_resonance": [bool(v) for v in result.near_resonance]}
