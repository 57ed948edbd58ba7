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


def save(ax, path):
    fig = ax.figure
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    _plt().close(fig)
    return path
