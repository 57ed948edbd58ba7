"""Cyclic symmetry of the stage: the planet rotation and its real irreducible blocks.

Turning the whole stage by one planet spacing $\\theta = 2\\pi/N$ maps planet
$n$ onto planet $n+1$ and rotates every central member's translation
$(x, y)$ by $\\theta$; call that orthogonal map $S$ (dof × dof). The mesh
rows then satisfy $S^\\top b_{n+1} = b_n$ (Lin & Parker 1999, §3). When every
planet's mesh stiffness is the same function of time — planets in phase
($z_s$ and $z_r$ multiples of $N$) and the same bolt pattern behind each
($n_b$ a multiple of $N$) — $S$ commutes with $M$, $C$, $K(t)$ at every
instant, so the homogeneous dynamics split into the real irreducible
subspaces of the cyclic group: $k = 0$ (rotational modes), $k = N/2$ for
even $N$, and the 2-D pairs $0 < k < N/2$ (translational and planet modes),
where $S$ turns by $k\\theta$. On a 2-D pair,
$J = (S - \\cos k\\theta)/\\sin k\\theta$ is a complex structure
($J^2 = -1$) that commutes with the dynamics, so half of the pair's basis
determines the rest: $\\Phi J u = J \\Phi u$. The periodic solve uses this
to integrate 23 instead of 35 columns for the paper's stage, each in a
smaller block (`periodic_maps.py`). Forcing (errors) need not be
symmetric: it is projected onto every block.

Everything here depends only on the layout (static integers), so it is
plain numpy, evaluated once when a solve is traced.
"""

import numpy as np

from .._gears.planetary import PlanetaryGears
from .layout import Layout


def cyclic_symmetric(gears: PlanetaryGears, n_bolts: int) -> bool:
    """True when every planet sees the same mesh stiffness at every instant (see the module doc).

    **Arguments:**

    - `gears`.
    - `n_bolts`, the ring's bolt count.
    """
    n = gears.n_planets
    return n > 1 and gears.sun.n_teeth % n == 0 and gears.ring.n_teeth % n == 0 and n_bolts % n == 0


def planet_rotation(layout: Layout) -> np.ndarray:
    """The orthogonal map $S$ (dof × dof): planet n → n+1, central $(x, y)$ turned by $2\\pi/N$."""
    n = layout.n_planets
    th = 2 * np.pi / n
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    s = np.zeros((layout.size, layout.size))
    names = layout.names
    for member in ("c", "r", "s"):
        if f"x_{member}" in names:
            i, j = layout.index(f"x_{member}"), layout.index(f"y_{member}")
            s[np.ix_([i, j], [i, j])] = rot
        if f"u_{member}" in names:
            s[layout.index(f"u_{member}"), layout.index(f"u_{member}")] = 1.0
    for p in range(n):
        src, dst = layout.planet(p), layout.planet((p + 1) % n)
        for a, b in zip(src, dst):
            s[b, a] = 1.0
    return s


def _orthonormal_range(p: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    u, sv, _ = np.linalg.svd(p, full_matrices=False)
    return u[:, sv > tol]


def symmetry_blocks(layout: Layout) -> list[tuple[np.ndarray, bool]]:
    """Orthonormal bases of the real irreducible subspaces of $S$, as `(basis, paired)`.

    `basis` (dof, d). For a 2-D pair (`paired=True`) the basis is
    $[U, JU]$ with $U$ its first d/2 columns, so a map that commutes with
    $J$ is fixed by its action on $U$. Together the bases form an orthogonal
    matrix.
    """
    n = layout.n_planets
    s = planet_rotation(layout)
    powers = [np.linalg.matrix_power(s, m) for m in range(n)]
    blocks = []
    for k in range(n // 2 + 1):
        th = 2 * np.pi * k / n
        weight = 1.0 if k == 0 or 2 * k == n else 2.0
        proj = weight / n * np.sum([np.cos(th * m) * powers[m] for m in range(n)], axis=0)
        basis = _orthonormal_range(proj)
        if basis.shape[1] == 0:
            continue
        if weight == 1.0:
            blocks.append((basis, False))
            continue
        # Complex structure on the pair: J = (S - cos th)/sin th, J^2 = -1.
        j = (s - np.cos(th) * np.eye(layout.size)) / np.sin(th)
        us = []
        rest = basis
        while rest.shape[1] > 0:
            u = rest[:, 0] / np.linalg.norm(rest[:, 0])
            us.append(u)
            span = np.stack([v for w in us for v in (w, j @ w)], axis=1)
            rest = _orthonormal_range(rest - span @ (span.T @ rest))
        u = np.stack(us, axis=1)
        blocks.append((np.concatenate([u, j @ u], axis=1), True))
    return blocks
