"""Matplotlib figures for jaxgear results (optional: imported on demand)."""

import numpy as np


def _plt():
    # The backend is the caller's choice (the CLI picks Agg; notebooks keep inline).
    import matplotlib.pyplot as plt

    return plt


def _ticker():
    import matplotlib.ticker

    return matplotlib.ticker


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


def plot_sleeve_study(
    study, ax=None, title: str | None = "Ring–planet mesh stiffness against sleeve thickness (paper Fig. 7)"
):
    """Ring–planet mesh stiffness for each sleeve thickness (paper Fig. 7)."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.8))
    if title:
        ax.set_title(title, fontsize=9)
    phase = np.asarray(study.phase)
    for t, k in zip(np.asarray(study.thickness), np.asarray(study.stiffness)):
        x = np.concatenate([phase, phase + 1])
        ax.step(x, np.tile(k, 2) / 1e9, where="post", label=f"t = {t * 1e3:.0f} mm")
    ax.axhline(float(study.rigid_mean) / 1e9, color="k", ls="--", lw=0.8, label="rigid ring (mean)")
    ax.axhline(float(study.rim_only_mean) / 1e9, color="grey", ls=":", lw=0.8, label="rigid sleeve (mean)")
    ax.set_xlabel("mesh cycles")
    ax.set_ylabel("ring–planet mesh stiffness (10⁹ N/m)")
    ax.set_yscale("log")
    # One scaling: the axis is in 10⁹ N/m, so its ticks are plain numbers (0.2, 0.5, 1, 2),
    # not powers of ten again.
    ticker = _ticker()
    ax.yaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(ticker.NullFormatter())
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_campbell(diagram, ax=None, lines=("mesh", "bolt"), min_mesh_energy: float = 0.1, title=None):
    """Campbell diagram: tracked natural frequencies (Hz) against input speed (rpm) with the
    excitation lines, one colour per mesh harmonic, and the resonances marked and labelled.

    A crossing is marked filled and labelled with its speed where the line can excite the mode
    (Parker 2000's phasing rule) and the mode holds at least `min_mesh_energy` of its strain
    energy in the meshes (the crossings `jaxgear campbell` prints and `speed_sweep` flags);
    hollow where it is excitable with less mesh energy. The frequency axis ends a little above
    the highest line drawn at the top speed or the highest marked crossing.
    """
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 4.8))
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
            rpm, f, styles.get(kind, "-"), color="0.35" if kind == "rotational" else "0.65", lw=1, label=label
        )
    colour = {}
    for name in lines:
        for h in range(1, diagram.harmonics + 1) if name == "mesh" else (1,):
            colour[(name, h)] = f"C{h}" if name == "mesh" else "C0"
            lab = f"{h}× mesh frequency" if name == "mesh" else "bolt passing"
            ax.plot(rpm, diagram.line(name, h), color=colour[(name, h)], lw=1.1, label=lab)
    top = max(float(np.max(diagram.line(name, h))) for name, h in colour)
    marked = []
    for c in diagram.crossings(tuple(lines)):
        if not c.excitable:
            continue
        strong = c.mesh_energy >= min_mesh_energy
        ax.plot(
            c.speed_rpm,
            c.frequency,
            "o",
            ms=6 if strong else 4,
            color=colour[(c.line, c.harmonic)],
            mfc=colour[(c.line, c.harmonic)] if strong else "none",
        )
        if strong:
            marked.append(c)
    for k, c in enumerate(sorted(marked, key=lambda c: c.speed_rpm)):
        ax.annotate(
            f"{c.speed_rpm:.0f} rpm",
            (c.speed_rpm, c.frequency),
            xytext=(5, 6 if k % 2 == 0 else -11),
            textcoords="offset points",
            fontsize=7,
            color=colour[(c.line, c.harmonic)],
        )
    if marked:
        top = max(top, max(c.frequency for c in marked))
    ax.plot([], [], "o", color="k", ms=6, label=f"resonance (≥ {min_mesh_energy:.0%} mesh energy)")
    ax.plot([], [], "o", color="k", mfc="none", ms=4, label="excitable, less mesh energy")
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, 1.15 * top)
    ax.set_xlabel("input (sun) speed (rpm)")
    ax.set_ylabel("natural frequency (Hz), carrier frame")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    if title is not None:
        ax.set_title(title, fontsize=9)
    return ax


def plot_speed_sweep(result, title=None):
    """The speed sweep (`jaxgear.speed_sweep`) as two panels against input speed (rpm): the
    dynamic factors (top) and the max-based load-sharing coefficients (bottom) of both meshes.

    Speeds whose solve failed are marked with a cross on the speed axis of both panels (their
    values are NaN, not left out silently); the flagged resonances are vertical lines, labelled
    once above the top panel (raised to a level of their own where they would meet). Returns the figure.
    """
    plt = _plt()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True)
    rpm = result.speeds_rpm
    failed = ~np.asarray(result.ok)
    for name, colour in (("external", "C0"), ("internal", "C1")):
        mesh = "sun" if name == "external" else "ring"
        top.plot(
            rpm,
            result.column(f"dynamic_factor_{name}"),
            "-o",
            ms=3,
            color=colour,
            label=f"{name} ({mesh} meshes)",
        )
        bottom.plot(rpm, result.column(name), "-o", ms=3, color=colour, label=f"{name} ({mesh} meshes)")
    top.set_ylabel("dynamic factor $K_v$\n(peak mesh force / nominal)", fontsize=8)
    bottom.set_ylabel("load-sharing coefficient\n(max-based)", fontsize=8)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        if failed.any():
            ax.plot(
                rpm[failed],
                np.zeros(failed.sum()),
                "x",
                color="C3",
                ms=7,
                mew=1.5,
                transform=ax.get_xaxis_transform(),
                clip_on=False,
                label=f"solve failed ({int(failed.sum())} speed{'s' if failed.sum() > 1 else ''})",
            )
    shown = [
        r for r in sorted(result.resonances, key=lambda r: r.speed_rpm) if rpm[0] <= r.speed_rpm <= rpm[-1]
    ]
    tags = []
    for r in shown:
        for ax in (top, bottom):
            ax.axvline(r.speed_rpm, color="0.5", lw=0.8, ls=":")
        tags.append(
            top.annotate(
                f"{r.line} ×{r.harmonic}: {r.frequency:.0f} Hz",
                (r.speed_rpm, 1.0),
                xytext=(0, 3),
                textcoords="offset points",
                xycoords=("data", "axes fraction"),
                fontsize=6.5,
                ha="center",
                va="bottom",
            )
        )
    bottom.set_xlabel("input (sun) speed (rpm)")
    handles, labels = bottom.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle(title or "Speed sweep: dynamic factors and load sharing (resonances dotted)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    if tags:
        _stack_labels(fig, tags)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def _stack_labels(fig, labels, gap: float = 6.0, step: float = 9.0) -> None:
    """Raise each of `labels` (annotations above an axes, in order along x) to the lowest level
    where it clears the labels already there by `gap` pixels; levels `step` points apart."""
    fig.draw_without_rendering()
    right_edges: list[float] = []  # per level, the right edge of its last label (pixels)
    for label in labels:
        box = label.get_window_extent()
        level = next((k for k, edge in enumerate(right_edges) if box.x0 > edge + gap), len(right_edges))
        if level == len(right_edges):
            right_edges.append(box.x1)
        right_edges[level] = box.x1
        label.xyann = (0, 3 + step * level)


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


PLANET_STYLES = ("-", "--", "-.", ":")  # planets told apart by line style as well as colour


def _alike(shares, m: int, n: int) -> bool:
    # Planets m and n's load ratios within 0.2 % of the plotted range of each other.
    tol = 2e-3 * max(float(np.nanmax(shares) - np.nanmin(shares)), 1e-12)
    return bool(np.nanmax(np.abs(shares[:, m] - shares[:, n])) <= tol)


def plot_load_sharing(ls, cycles: int = 2, title: str | None = None):
    """Each planet's load ratio over `cycles` mesh periods, both meshes, with its mean and peak as bars.

    $b_n(t) = N F_n(t) / \\sum_m F_m(t)$ (`planet_shares`): planet $n$'s mesh force over the
    mean of all planets' at that instant (1 for equal sharing; paper Fig. 8). Left: $b_n$ over
    the first `cycles` mesh periods of the steady-state window (the pattern repeats every
    fundamental period); right: each planet's mean of $b_n$ and its peak over the whole window
    (the max-based coefficient is the largest peak). `title`: the design, speed and torque, as
    the caller knows them (default: what the result knows). Returns the figure.
    """
    plt = _plt()
    fig, axes = plt.subplots(
        2, 2, figsize=(9, 5.4), sharey="row", gridspec_kw={"width_ratios": (3, 1)}, squeeze=False
    )
    time, sun, ring = planet_shares(ls)
    sim = ls.simulation
    ts = np.asarray(sim.ts)
    mesh_period = float((time[-1] - time[0]) / (ts[-1] - ts[0]))  # s per mesh period
    shown = (ts - ts[0]) <= cycles + 1e-9
    t_ms = (time - time[0]) * 1e3
    n_planets = sun.shape[1]
    for row, (shares, name, value) in enumerate(
        (
            (sun, "external: sun–planet meshes", ls.external),
            (ring, "internal: ring–planet meshes", ls.internal),
        )
    ):
        a, bars = axes[row]
        for n in range(n_planets):
            # A planet whose curves (both meshes) lie on an earlier one's, within 0.2 % of the
            # plotted range, says so: it is drawn under that one.
            twin = next((m for m in range(n) if _alike(sun, m, n) and _alike(ring, m, n)), None)
            a.plot(
                t_ms[shown],
                shares[shown, n],
                PLANET_STYLES[n % len(PLANET_STYLES)],
                color=f"C{n}",
                lw=1.2,
                label=f"planet {n + 1}" + ("" if twin is None else f" (≈ planet {twin + 1})"),
            )
        a.axhline(1.0, color="0.6", lw=0.6)
        a.set_ylabel("load ratio $b_n$")
        a.set_title(f"{name}: max-based coefficient {float(value):.4f}", fontsize=9, loc="left")
        a.grid(alpha=0.3)
        x = np.arange(n_planets)
        means, peaks = np.nanmean(shares, axis=0), np.nanmax(shares, axis=0)
        # Bars from equal sharing (1): above it a planet carries more than its share.
        colours = [f"C{n}" for n in x]
        bars.bar(x - 0.2, means - 1.0, 0.4, bottom=1.0, color=colours, alpha=0.45, label="mean")
        bars.bar(x + 0.2, peaks - 1.0, 0.4, bottom=1.0, color=colours, label="peak")
        bars.axhline(1.0, color="0.6", lw=0.6)
        bars.set_xticks(x, [f"{n + 1}" for n in x])
        bars.set_title("per planet: mean (light), peak", fontsize=9)
        bars.grid(alpha=0.3, axis="y")
        if row == 1:
            bars.set_xlabel("planet")
    low = min(np.nanmin(sun), np.nanmin(ring))
    high = max(np.nanmax(sun), np.nanmax(ring))
    pad = 0.1 * max(high - low, 1e-3)
    for row in range(2):
        axes[row][0].set_ylim(low - pad, high + pad)
    axes[1][0].set_xlabel(f"time in the steady-state window (ms); mesh period {mesh_period * 1e3:.3f} ms")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=n_planets, fontsize=8, frameon=False)
    if title is None:
        title = f"Load sharing of {n_planets} planets, mesh frequency {1 / mesh_period:.1f} Hz"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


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
    """Write the figure of `ax` (an axes or a figure) to `path` and close it."""
    fig = ax if hasattr(ax, "savefig") else ax.figure
    if not fig.legends:  # a figure-level legend has its layout set where it was placed
        fig.tight_layout()
    fig.savefig(path, dpi=130)
    _plt().close(fig)
    return path
