"""Natural frequencies against speed (Campbell diagram), with the carrier frame's terms.

In the carrier frame the stage's free vibration at carrier speed $\\Omega_c$ is

$$M\\ddot q + \\Omega_c G\\,\\dot q + (K - \\Omega_c^2 K_\\Omega)\\,q = 0$$

(Lin & Parker 1999, J. Vib. Acoust. 121:316, eq. 1; $G$ gyroscopic, skew;
$K_\\Omega$ centripetal; meshes at their cycle-mean stiffness, as in
`modes`). With $q = \\phi e^{\\lambda t}$ it is the quadratic eigenproblem
$(\\lambda^2 M + \\lambda\\Omega_c G + K_\\Omega')\\phi = 0$, solved here as the
first-order one, $\\lambda = i\\omega$. At $\\Omega_c = 0$ it is `modes`.
The gyroscopic coupling splits each degenerate (translational, planet) pair
into a forward and a backward whirl; the mode kinds of Lin & Parker stay
(cyclic symmetry holds at any speed; Cooley & Parker 2012, J. Sound Vib.
331:2004) and are read off each mode as in `modes`. Modes are tracked from
speed to speed by the modal assurance criterion (mass-weighted, complex
shapes) and an optimal assignment, so column $j$ of `frequencies` is one
mode over the whole range.

Excitation lines: the mesh frequency $f_m = z_r\\Omega_c/2\\pi$ and its
harmonics, and the bolt-passing frequency $f_b = n_b\\Omega_c/2\\pi$ (each
planet passes the ring's $n_b$ bolts once per carrier turn). Which mode kind a
harmonic $h$ of the mesh frequency can excite follows Parker (2000, J. Sound
Vib. 236:561) for $N$ equally spaced identical planets: with
$l = h z_s \\bmod N$, rotational modes if $l = 0$, translational if
$l = 1$ or $N - 1$, planet modes otherwise (the same rule with $n_b$ for the
bolt passing). Errors that differ between planets break the rule; a crossing
of a mode the rule excludes is still listed, marked not excitable.
"""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from scipy.optimize import linear_sum_assignment

from .._core.program import program
from .._system.lumped_stage import LumpedStage
from .._system.system import PlanetarySystem
from .matrices import rotating_frame_matrices, stage_layout, stage_matrices, stage_mesh_rows
from .modes import classify, mean_stage

#: Excitation lines of a Campbell diagram.
LINES = ("mesh", "bolt")


class Crossing(eqx.Module):
    """Where an excitation line meets a natural frequency (interpolated between two speeds).

    **Fields:** `line` (`"mesh"` or `"bolt"`), `harmonic` (1, 2, ...), `mode`
    (column of `Campbell.frequencies`), `kind` (the mode's), `speed` (input
    speed, rad/s), `frequency` (Hz), `excitable` (by the phasing rule of
    Parker 2000 for identical, equally spaced planets), `mesh_energy` (the
    mode's share of strain energy in both meshes there, 0 to 1: how strongly
    the mesh excitation drives it).
    """

    line: str = eqx.field(static=True)
    harmonic: int = eqx.field(static=True)
    mode: int = eqx.field(static=True)
    kind: str = eqx.field(static=True)
    speed: float = eqx.field(static=True)
    frequency: float = eqx.field(static=True)
    excitable: bool = eqx.field(static=True)
    mesh_energy: float = eqx.field(static=True)

    @property
    def speed_rpm(self) -> float:
        """The input speed of the crossing (rpm)."""
        return self.speed * 30.0 / math.pi


class Campbell(eqx.Module):
    """Natural frequencies against input speed, tracked mode by mode.

    **Fields:** `speeds` (S,), input (sun) speed, rad/s; `carrier_speeds`
    (S,), rad/s; `frequencies` (S, ndof), Hz, column $j$ one tracked mode
    (ordered by frequency at the first speed); `kinds` (ndof,) the kind of each
    tracked mode (`"mixed"` where it changes over the range);
    `mesh_frequency`, `bolt_passing_frequency` (S,), Hz; `sun_mesh_energy`,
    `ring_mesh_energy` (S, ndof), each tracked mode's share of strain energy in the
    sun resp. ring meshes (`mesh_energy`); `harmonics`, the
    mesh harmonics drawn and searched; `n_planets`, `sun_teeth`, `n_bolts`.
    """

    speeds: np.ndarray
    carrier_speeds: np.ndarray
    frequencies: np.ndarray
    mesh_frequency: np.ndarray
    bolt_passing_frequency: np.ndarray
    sun_mesh_energy: np.ndarray
    ring_mesh_energy: np.ndarray
    kinds: tuple[str, ...] = eqx.field(static=True)
    harmonics: int = eqx.field(static=True)
    n_planets: int = eqx.field(static=True)
    sun_teeth: int = eqx.field(static=True)
    n_bolts: int = eqx.field(static=True)

    def line(self, name: str, harmonic: int = 1) -> np.ndarray:
        """An excitation line (S,), Hz: `harmonic` times the mesh or bolt-passing frequency."""
        if name not in LINES:
            raise ValueError(f"line={name!r} is invalid: it must be one of {list(LINES)}.")
        base = self.mesh_frequency if name == "mesh" else self.bolt_passing_frequency
        return harmonic * base

    def excites(self, name: str, harmonic: int, kind: str) -> bool:
        """Whether harmonic `harmonic` of line `name` excites modes of `kind` (Parker 2000)."""
        teeth = self.sun_teeth if name == "mesh" else self.n_bolts
        return phasing_excites(harmonic * teeth, self.n_planets, kind)

    def crossings(self, lines: tuple[str, ...] = LINES) -> tuple[Crossing, ...]:
        """Every crossing of a line (each harmonic) with a tracked mode, by speed."""
        out = []
        for name in lines:
            harmonics = range(1, self.harmonics + 1) if name == "mesh" else (1,)
            for h in harmonics:
                gap = self.line(name, h)[:, None] - self.frequencies
                for j in range(self.frequencies.shape[1]):
                    g = gap[:, j]
                    if np.all(self.frequencies[:, j] <= 0.0):
                        continue  # rigid-body mode
                    for i in np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]:
                        w = g[i] / (g[i] - g[i + 1])  # linear interpolation of the gap
                        speed = float(self.speeds[i] + w * (self.speeds[i + 1] - self.speeds[i]))
                        freq = float(
                            self.frequencies[i, j] + w * (self.frequencies[i + 1, j] - self.frequencies[i, j])
                        )
                        share = self.sun_mesh_energy[:, j] + self.ring_mesh_energy[:, j]
                        energy = float(share[i] + w * (share[i + 1] - share[i]))
                        excitable = self.excites(name, h, self.kinds[j])
                        out.append(Crossing(name, h, j, self.kinds[j], speed, freq, excitable, energy))
        return tuple(sorted(out, key=lambda c: c.speed))


def phasing_excites(order: int, n_planets: int, kind: str) -> bool:
    """Parker (2000): excitation of order `order` (h z_s, or h n_b) and equally spaced planets excites `kind`.

    $l = $ `order` mod N: rotational modes if $l = 0$, translational if
    $l = \\pm 1$, planet modes otherwise; `"mixed"` modes (no structure) always.
    """
    n = int(n_planets)
    rest = int(order) % n
    if kind == "rotational":
        return rest == 0
    if kind == "translational":
        return rest in (1, n - 1)
    if kind == "planet":
        return rest not in (0, 1, n - 1)
    return True


@program
def _rotating_matrices(stage: LumpedStage, carrier_speeds):
    # M (ndof,); per speed the gyroscopic Omega G and stiffness K - Omega^2 K_Omega; the elastic K;
    # the mesh rows scaled by sqrt(k) (sun, ring), for the meshes' share of the strain energy.
    m, k = stage_matrices(stage)  # carrier at rest in `stage`: K with no centripetal term
    g, k_om = rotating_frame_matrices(stage_layout(stage), m)
    bs, br, ks, kr = stage_mesh_rows(stage)
    w = carrier_speeds[:, None, None]
    return m, w * g, k - w**2 * k_om, k, bs * jnp.sqrt(ks)[:, None], br * jnp.sqrt(kr)[:, None]


def mesh_energy(shapes, k, rows):
    """Share of each mode's strain energy in the meshes `rows` (rows scaled by $\\sqrt{k}$): (modes,).

    $\\sum_n k_n |b_n^\\top\\phi|^2 / \\phi^H K \\phi$ with the elastic $K$ (no centripetal term):
    the modal strain energy criterion of Lin & Parker (1999) for which modes the mesh
    stiffness variation and mesh errors drive.
    """
    total = np.real(np.sum(shapes.conj() * (k @ shapes), axis=0))
    return np.sum(np.abs(rows @ shapes) ** 2, axis=0) / np.where(total > 0, total, np.inf)


def _quadratic_modes(m, g, k):
    # lambda^2 M + lambda G + K = 0 as a first-order problem; frequencies (Hz) ascending and
    # mass-normalised complex position shapes (ndof, ndof).
    n = m.shape[0]
    s = 1.0 / np.sqrt(m)
    # In mass-scaled coordinates (x = M^1/2 q): A = [[0, I], [-K~, -G~]].
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -(s[:, None] * k * s[None, :])
    a[n:, n:] = -(s[:, None] * g * s[None, :])
    lam, vec = np.linalg.eig(a)
    im = np.imag(lam)
    keep = np.argsort(-im)[:n]  # one of each +-i omega pair (rigid-body: the ~0 ones)
    omega = np.abs(im[keep])
    order = np.argsort(omega)
    keep, omega = keep[order], omega[order]
    shapes = s[:, None] * vec[:n, keep]
    norm = np.sqrt(np.sum(m[:, None] * np.abs(shapes) ** 2, axis=0))
    return omega / (2 * np.pi), shapes / np.where(norm > 0, norm, 1.0)


def campbell(system: PlanetarySystem, speeds, *, harmonics: int = 3, rigid_ring: bool = False) -> Campbell:
    """Natural frequencies against input speed, with the mesh-frequency and bolt-passing lines.

    **Arguments:**

    - `system`: a `PlanetarySystem` (meshes at their cycle-mean stiffness,
      the ring mesh mid-way between bolts, as in `modes`).
    - `speeds`: input (sun) speeds, rad/s, a non-empty 1-D sequence of
      finite values >= 0, ascending.
    - `harmonics`: mesh-frequency harmonics to draw and search for crossings.
    - `rigid_ring`: drop the ring's structural compliance.

    **Returns:** a `Campbell`; `Campbell.crossings()` lists where the lines
    meet the tracked modes. At speed 0 the frequencies are those of `modes`.

    **Raises:** `ValueError` naming a bad `speeds` or `harmonics`.
    """
    speeds = np.asarray(speeds, dtype=np.float64)
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError(f"speeds: must be a non-empty 1-D sequence (rad/s), got shape {speeds.shape}.")
    if not np.all(np.isfinite(speeds)) or np.any(speeds < 0):
        raise ValueError(
            f"speeds={speeds.tolist()!r} is invalid: every speed must be finite and >= 0 (rad/s)."
        )
    if np.any(np.diff(speeds) <= 0):
        raise ValueError(f"speeds={speeds.tolist()!r} is invalid: they must be strictly ascending.")
    if not isinstance(harmonics, int) or isinstance(harmonics, bool) or harmonics < 1:
        raise ValueError(f"harmonics={harmonics!r} is invalid: it must be an integer >= 1.")
    stage = mean_stage(system, rigid_ring=rigid_ring)  # carrier at rest: K without K_Omega
    g = system.gears
    sun_teeth, ring_teeth, n_bolts = g.sun.n_teeth, g.ring.n_teeth, system.ring_structure.n_bolts
    ratio = sun_teeth / (sun_teeth + ring_teeth)  # ring fixed
    carrier = speeds * ratio
    m, gyro, stiff, elastic, rows_s, rows_r = (
        np.asarray(a) for a in _rotating_matrices(stage, jnp.asarray(carrier))
    )
    names = stage_layout(stage).names
    freqs = np.zeros((speeds.size, m.size))
    energy = np.zeros((2, speeds.size, m.size))
    kinds_by_speed = []
    previous = None
    for i in range(speeds.size):
        f, shapes = _quadratic_modes(m, gyro[i], stiff[i])
        if previous is not None:
            # Modal assurance (mass-weighted, complex): match each tracked mode to a new one.
            mac = np.abs(previous.conj().T @ (m[:, None] * shapes)) ** 2
            rows, cols = linear_sum_assignment(-mac)
            perm = cols[np.argsort(rows)]
            f, shapes = f[perm], shapes[:, perm]
        freqs[i] = f
        energy[0, i], energy[1, i] = (
            mesh_energy(shapes, elastic, rows_s),
            mesh_energy(shapes, elastic, rows_r),
        )
        kinds_by_speed.append(classify(np.abs(shapes), m, names))
        previous = shapes
    kinds = tuple(
        k0 if all(ks[j] == k0 for ks in kinds_by_speed) else "mixed" for j, k0 in enumerate(kinds_by_speed[0])
    )
    return Campbell(
        speeds=speeds,
        carrier_speeds=carrier,
        frequencies=freqs,
        mesh_frequency=ring_teeth * carrier / (2 * np.pi),
        bolt_passing_frequency=n_bolts * carrier / (2 * np.pi),
        sun_mesh_energy=energy[0],
        ring_mesh_energy=energy[1],
        kinds=kinds,
        harmonics=harmonics,
        n_planets=system.n_planets,
        sun_teeth=sun_teeth,
        n_bolts=n_bolts,
    )
