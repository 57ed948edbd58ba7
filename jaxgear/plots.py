"""Matplotlib figures for jaxgear results (optional: imported on demand)."""

import numpy as np


def _plt():
    # The backend is the caller's choice (the CLI picks Agg; notebooks keep inline).
    import matplotlib.pyplot as plt

    return plt


def plot_mesh_stiffness(results, cycles: int = 2, ax=None):
    """Plot `MeshStiffness` results over `cycles` mesh cycles (stiffness in 1e9 N/m)."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5))
    for res in results:
        phase = np.asarray(res.phase)
        k = np.asarray(res.stiffness)
        x = np.concatenate([phase + c for c in range(cycles)])
        y = np.tile(k, cycles)
        label = {"sun": "sun–planet", "ring": "ring–planet"}[res.mesh]
        if res.mesh == "ring":
            label += (
                " (rigid ring)"
                if res.rigid_ring
                else f" (bolt angle {np.degrees(float(res.bolt_angle)):.1f}°)"
            )
        ax.step(x, y / 1e9, where="post", label=f"{label}, ε = {float(res.contact_ratio):.3f}")
    ax.set_xlabel("mesh cycles")
    ax.set_ylabel("mesh stiffness (10⁹ N/m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_tooth_profile(profile, ax=None, teeth: int = 1, label=None, legend: bool = True):
    """Draw a `ToothProfile` (`jaxgear.tooth_profile`): root land, fillet, involute, tip, both flanks.

    Coordinates in mm, tooth centre line vertical; `teeth` neighbouring teeth
    (odd) are drawn by turning the tooth by its pitch angle. The form circle is
    marked on each flank; `legend=False` leaves the legend to the caller.
    """
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    radius = np.asarray(profile.radius) * 1e3
    beta = np.asarray(profile.half_angle)
    # One tooth: the mirrored flank (root to tip) then the flank (tip to root); the pitch angle is
    # twice the half-angle of the space centre, the profile's first point (pi / z).
    half_pitch = float(beta[0])
    angles = np.concatenate([-beta, beta[::-1]])
    radii = np.concatenate([radius, radius[::-1]])
    segment = np.concatenate([np.asarray(profile.segment), np.asarray(profile.segment)[::-1]])
    colours = {0: "0.5", 1: "C3", 2: "C0", 3: "0.5"}
    for k in range(-(teeth // 2), teeth // 2 + 1):
        turn = 2 * half_pitch * k
        x = radii * np.sin(angles + turn)
        y = radii * np.cos(angles + turn)
        for seg, colour in colours.items():
            sel = segment == seg
            ax.plot(np.where(sel, x, np.nan), np.where(sel, y, np.nan), color=colour, lw=1.2)
    form = float(profile.form_radius) * 1e3
    i = int(np.argmin(np.abs(radius - form) + 1e9 * (np.asarray(profile.segment) != 2)))
    for sign in (-1, 1):
        ax.plot(radius[i] * np.sin(sign * beta[i]), radius[i] * np.cos(sign * beta[i]), "k.", ms=5)
    ax.plot([], [], color="C3", label="trochoidal fillet")
    ax.plot([], [], color="C0", label="involute")
    ax.plot([], [], "k.", label=f"form circle, r = {form:.3f} mm")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm from the gear centre)")
    ax.set_title(label or f"undercut: {bool(profile.undercut)}", fontsize=9)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=7)
    return ax


def plot_sleeve_study(study, ax=None):
    """Ring–planet mesh stiffness for each sleeve thickness (paper Fig. 7)."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.8))
    phase = np.asarray(study.phase)
    for t, k in zip(np.asarray(study.thickness), np.asarray(study.stiffness)):
        x = np.concatenate([phase, phase + 1])
        ax.step(x, np.tile(k, 2) / 1e9, where="post", label=f"t = {t * 1e3:.0f} mm")
    ax.axhline(float(study.rigid_mean) / 1e9, color="k", ls="--", lw=0.8, label="rigid ring (mean)")
    ax.axhline(float(study.rim_only_mean) / 1e9, color="grey", ls=":", lw=0.8, label="rigid sleeve (mean)")
    ax.set_xlabel("mesh cycles")
    ax.set_ylabel("ring–planet mesh stiffness (10⁹ N/m)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_campbell(diagram, ax=None, lines=("mesh", "bolt")):
    """Campbell diagram: tracked natural frequencies (Hz) against input speed (rpm), with the mesh
    harmonics and the bolt passing; excitable crossings (Parker 2000's phasing rule) circled."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    rpm = np.asarray(diagram.speeds) * 30.0 / np.pi
    styles = {"rotational": "-", "translational": "--", "planet": ":", "mixed": "-."}
    seen = set()
    for j, kind in enumerate(diagram.kinds):
        f = np.asarray(diagram.frequencies[:, j])
        if np.all(f <= 0):
            continue
        label = f"{kind} modes" if kind not in seen else None
        seen.add(kind)
        ax.plot(
            rpm, f, styles.get(kind, "-"), color="C0" if kind == "rotational" else "C7", lw=1, label=label
        )
    for name in lines:
        for h in range(1, diagram.harmonics + 1) if name == "mesh" else (1,):
            lab = f"{h}× mesh frequency" if name == "mesh" else "bolt passing"
            ax.plot(
                rpm,
                diagram.line(name, h),
                color="C3" if name == "mesh" else "C2",
                lw=0.8,
                alpha=0.8,
                label=lab,
            )
    for c in diagram.crossings(tuple(lines)):
        if c.excitable:
            ax.plot(c.speed_rpm, c.frequency, "o", mfc="none", color="k", ms=6)
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, 1.1 * float(np.max(diagram.frequencies[:, -1])))
    ax.set_xlabel("input speed (rpm)")
    ax.set_ylabel("natural frequency (Hz)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_speed_sweep(result, ax=None):
    """Dynamic factors and max-based coefficients of both meshes against input speed (rpm);
    the resonances the sweep flags as vertical lines."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    rpm = result.speeds_rpm
    for name, style in (("external", "C0"), ("internal", "C1")):
        ax.plot(
            rpm,
            result.column(f"dynamic_factor_{name}"),
            "-o",
            ms=3,
            color=style,
            label=f"dynamic factor, {name}",
        )
        ax.plot(rpm, result.column(name), "--", color=style, label=f"load-sharing coefficient, {name}")
    for r in result.resonances:
        ax.axvline(r.speed_rpm, color="grey", lw=0.8, ls=":")
        ax.annotate(
            f"{r.line}×{r.harmonic}, {r.frequency:.0f} Hz",
            (r.speed_rpm, 0.02),
            rotation=90,
            fontsize=6,
            va="bottom",
            xycoords=("data", "axes fraction"),
            ha="right",
        )
    ax.set_xlabel("input speed (rpm)")
    ax.set_ylabel("factor")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return ax


def plot_pareto(front, ax=None, xscale: float = 1.0, yscale: float = 1.0, xlabel=None, ylabel=None):
    """A `ParetoFront`: the second objective against the first, the anchors marked, failed points as
    crosses, dominated points (e.g. a solve's local minimum) hollow and off the line.

    `xscale`, `yscale` multiply the values (e.g. 1e6 for um); the labels
    default to the terms' names.
    """
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    ok, dominated = front.ok, front.dominated
    order = np.argsort(front.first)
    keep = order[(ok & ~dominated)[order]]
    ax.plot(front.first[keep] * xscale, front.second[keep] * yscale, "-o", ms=4, label="front (converged)")
    ax.plot(
        front.first[:2] * xscale, front.second[:2] * yscale, "s", ms=7, mfc="none", color="k", label="anchors"
    )
    if dominated.any():
        x, y = front.first[dominated] * xscale, front.second[dominated] * yscale
        ax.plot(x, y, "o", ms=5, mfc="none", color="0.5", label="dominated (off the front)")
    if not ok.all():
        ax.plot(front.first[~ok] * xscale, front.second[~ok] * yscale, "x", color="C3", label="not converged")
    ax.set_xlabel(xlabel or front.objectives[0])
    ax.set_ylabel(ylabel or front.objectives[1])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def planet_shares(ls):
    """Per-planet load-sharing coefficient over time, $b_n(t) = N F_n(t) / \\sum_m F_m(t)$, of both
    meshes (paper Fig. 8): `(time_s, sun (times, planets), ring (times, planets))`; NaN where a mesh
    kind carries no load."""
    sim = ls.simulation
    out = []
    for forces in (np.asarray(sim.mesh_forces_sun), np.asarray(sim.mesh_forces_ring)):
        total = forces.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            out.append(np.where(total > 0, forces.shape[1] * forces / total, np.nan))
    return np.asarray(sim.time), out[0], out[1]


def plot_load_sharing(ls, ax=None):
    """Load-sharing coefficient of each planet over time, sun (external) and ring (internal)
    meshes (paper Fig. 8), from a `LoadSharing`; the max-based coefficients as dotted lines."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    time, sun, ring = planet_shares(ls)
    t_ms = (time - time[0]) * 1e3
    for a, shares, name, value in (
        (ax[0], sun, "external (sun–planet)", ls.external),
        (ax[1], ring, "internal (ring–planet)", ls.internal),
    ):
        for n in range(shares.shape[1]):
            a.plot(t_ms, shares[:, n], lw=0.8, label=f"planet {n + 1}")
        a.axhline(float(value), color="k", ls=":", lw=0.8, label=f"max-based {float(value):.4f}")
        a.set_ylabel(f"b_n, {name.split()[0]}")
        a.set_title(name, fontsize=8)
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=4)
    ax[1].set_xlabel("time in the steady-state window (ms)")
    return ax[1]


def plot_tooth_profiles(profiles, labels, teeth: int = 3):
    """The generated teeth of several gears side by side (`jaxgear.tooth_profile` of each), one panel
    a gear, `teeth` teeth each; returns the first panel's axes (its figure holds them all)."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(profiles), figsize=(4 * len(profiles), 2.7), squeeze=False)
    for i, (ax, profile, label) in enumerate(zip(axes[0], profiles, labels)):
        form = float(profile.form_radius) * 1e3
        plot_tooth_profile(
            profile, ax, teeth=teeth, label=f"{label}; form circle r = {form:.3f} mm", legend=False
        )
        if i:
            ax.set_ylabel("")
    handles, names = axes[0][0].get_legend_handles_labels()
    names = [n.split(",")[0] for n in names]  # the form circle's radius is in each title
    fig.legend(handles, names, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return axes[0][0]


def plot_compliance_budget(budget, ax=None, title=None):
    """A `ComplianceBudget` (`jaxgear.compliance_budget`) as bars: each part's compliance (10⁻⁹ m/N)."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3))
    ax.barh([p.replace("_", " ") for p in budget.parts], np.asarray(budget.compliance) * 1e9)
    ax.set_xlabel("compliance (10⁻⁹ m/N)")
    if title is not None:
        ax.set_title(title, fontsize=9)
    return ax


def plot_sweep(table, ax=None, scale: float = 1e3, xlabel: str = "sleeve thickness t (mm)"):
    """A one-parameter `SweepTable` (`jaxgear.sweep`): each output against the swept value (times `scale`)."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    x = np.asarray(table.values)[:, 0] * scale
    for j, name in enumerate(table.outputs):
        ax.plot(x, np.asarray(table.coefficients)[:, j], "-o", ms=3, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("load-sharing coefficient (max-based)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def save(ax, path):
    fig = ax.figure
    if not fig.legends:  # a figure-level legend has its layout set where it was placed
        fig.tight_layout()
    fig.savefig(path, dpi=130)
    _plt().close(fig)
    return path
