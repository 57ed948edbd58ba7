"""The operating range: load sharing and dynamic factors against input speed, with resonances flagged.

`speed_sweep(system, speeds)` solves the periodic orbit at every speed (a
`sweep` over `input_speed`: vmapped, jitted chunks) and puts the stage's
Campbell diagram (`jaxgear.campbell`) beside it: a resonance is where a
mesh-frequency harmonic (or the bolt passing) meets a natural frequency of a
mode that the planets' phasing lets it excite (Parker 2000, see
`jaxgear/_dynamics/campbell.py`). Near one, the dynamic factors peak.
"""

from collections.abc import Sequence

import equinox as eqx
import numpy as np

from .._dynamics.campbell import LINES, Campbell, Crossing, campbell
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName
from .._system.system import PlanetarySystem
from .sweep import SweepTable, sweep

#: What `speed_sweep` reports at every speed.
SPEED_OUTPUTS = (
    "external",
    "internal",
    "mean_based_external",
    "mean_based_internal",
    "dynamic_factor_external",
    "dynamic_factor_internal",
)


class SpeedSweep(eqx.Module):
    """Result of `speed_sweep`.

    **Fields:** `speeds` (S,), input speed, rad/s; `table`, the `SweepTable`
    (columns `SPEED_OUTPUTS`, NaN where a solve failed, its `status` and
    `messages`); `campbell`, the `Campbell` diagram at the same speeds;
    `resonances`, the crossings inside the range of modes the line can
    excite (phasing rule) with at least `min_mesh_energy` of their strain
    energy in the meshes (`Crossing`s, by speed); `near_resonance` (S,) bool,
    such a mode within `margin` (relative) of a line at that speed; `margin`,
    `min_mesh_energy`.
    """

    speeds: np.ndarray
    table: SweepTable
    campbell: Campbell
    resonances: tuple[Crossing, ...] = eqx.field(static=True)
    near_resonance: np.ndarray
    margin: float = eqx.field(static=True)
    min_mesh_energy: float = eqx.field(static=True)

    def column(self, name: str) -> np.ndarray:
        """An output against speed (S,), e.g. `"dynamic_factor_internal"`."""
        return self.table.column(name)

    @property
    def speeds_rpm(self) -> np.ndarray:
        """The input speeds in rpm."""
        return self.speeds * 30.0 / np.pi

    @property
    def mesh_frequency(self) -> np.ndarray:
        """The mesh frequency at each speed (Hz)."""
        return self.campbell.mesh_frequency

    @property
    def ok(self) -> np.ndarray:
        """True where the solve at that speed succeeded (S,)."""
        return self.table.ok

    def format(self) -> str:
        """A text table: speed, mesh frequency, coefficients, dynamic factors, resonance flags."""
        head = f"{'rpm':>8} {'f_m Hz':>8} {'ext':>8} {'int':>8} {'K_v ext':>8} {'K_v int':>8}  note"
        rows = [head]
        cols = [
            self.column(o)
            for o in ("external", "internal", "dynamic_factor_external", "dynamic_factor_internal")
        ]
        for i in range(self.speeds.size):
            note = "near resonance" if self.near_resonance[i] else ""
            if not self.ok[i]:
                note = self.table.messages[i]
            vals = " ".join(f"{c[i]:8.4f}" for c in cols)
            rows.append(f"{self.speeds_rpm[i]:8.1f} {self.mesh_frequency[i]:8.1f} {vals}  {note}")
        for r in self.resonances:
            rows.append(
                f"resonance: {r.line} x{r.harmonic} meets mode {r.mode} ({r.kind}, {r.frequency:.1f} Hz, "
                f"{100 * r.mesh_energy:.0f} % mesh energy) at {r.speed_rpm:.1f} rpm"
            )
        return "\n".join(rows)


def speed_sweep(
    system: PlanetarySystem,
    speeds: Sequence[float] | np.ndarray,
    *,
    harmonics: int = 3,
    margin: float = 0.05,
    min_mesh_energy: float = 0.1,
    lines: tuple[str, ...] = LINES,
    chunk_size: int | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> SpeedSweep:
    """Load-sharing coefficients and dynamic factors against input speed, resonances flagged.

    **Arguments:**

    - `system`: a `PlanetarySystem`; only its `input_speed` is varied.
    - `speeds`: input (sun) speeds, rad/s, strictly ascending, > 0.
    - `harmonics`: mesh-frequency harmonics searched for resonances.
    - `margin`: a speed is `near_resonance` where a flagged mode lies
      within this fraction of a line's frequency (default 5 %).
    - `min_mesh_energy`: a crossing is a resonance where the mode is
      excitable (phasing rule) and holds at least this share of its strain
      energy in the meshes (default 0.1): modes with little mesh deflection
      are not driven by the mesh excitation (Lin & Parker 1999's strain-energy
      criterion).
    - `lines`: the excitation lines searched, of `"mesh"`, `"bolt"`.
    - `chunk_size`, `workers`, `progress`: as in `sweep`.
    - other keywords go to `load_sharing` (e.g. `method=`, default the periodic orbit).

    **Returns:** a `SpeedSweep`.

    **Raises:** `ValueError` naming a bad `speeds`, `harmonics`, `margin` or `lines`.
    """
    speeds = np.asarray(speeds, dtype=np.float64)
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError(f"speeds: must be a non-empty 1-D sequence (rad/s), got shape {speeds.shape}.")
    if not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError(
            f"speeds={speeds.tolist()!r} is invalid: every speed must be finite and > 0 (rad/s)."
        )
    if not (np.isfinite(margin) and 0.0 < float(margin) < 1.0):
        raise ValueError(f"margin={margin!r} is invalid: it must be in (0, 1).")
    if not (np.isfinite(min_mesh_energy) and 0.0 <= float(min_mesh_energy) <= 1.0):
        raise ValueError(f"min_mesh_energy={min_mesh_energy!r} is invalid: it must be in [0, 1].")
    for name in lines:
        if name not in LINES:
            raise ValueError(f"lines: {name!r} is invalid: it must be one of {list(LINES)}.")
    diagram = campbell(system, speeds, harmonics=harmonics)
    table = sweep(
        system,
        {"input_speed": speeds},
        outputs=SPEED_OUTPUTS,
        chunk_size=chunk_size,
        workers=workers,
        progress=progress,
        method=method,
        periods=periods,
        rigid_ring=rigid_ring,
    )
    resonances = tuple(
        c for c in diagram.crossings(lines) if c.excitable and c.mesh_energy >= min_mesh_energy
    )
    driven = diagram.sun_mesh_energy + diagram.ring_mesh_energy >= min_mesh_energy
    near = np.zeros(speeds.size, dtype=bool)
    for name in lines:
        for h in range(1, harmonics + 1) if name == "mesh" else (1,):
            f_line = diagram.line(name, h)[:, None]
            f_n = diagram.frequencies
            close = np.abs(f_line - f_n) <= margin * f_n
            excitable = np.array([diagram.excites(name, h, k) for k in diagram.kinds])
            near |= np.any(close & excitable[None, :] & driven & (f_n > 0), axis=1)
    return SpeedSweep(speeds, table, diagram, resonances, near, float(margin), float(min_mesh_energy))
