"""The paper's Table II: load-sharing coefficients for sleeve thicknesses of 6 and 9 mm.

Zhao et al. (2019) do not state their error magnitudes, number of planets,
speed or torque, so their numbers cannot be matched by construction. We
keep every other assumption of the preset (`PAPER_ASSUMPTIONS`) and fit one
error amplitude, under a stated error hypothesis, to the t = 6 mm internal
coefficient; the t = 6 mm external and both t = 9 mm coefficients are then
predictions, not fits. The hypotheses (`HYPOTHESES`):

- `"pin"`: planet 1's tangential pin-hole error, on top of the preset's
  other errors (its 2 um comprehensive mesh errors on every mesh): the
  default, today's table;
- `"ring_mesh"`: a comprehensive ring-mesh error on planet 1 alone (first
  harmonic, phase 0), every other error zero: the error type the paper
  names;
- `"tolerance"`: one fixed random draw (`TOLERANCE_SEED`) of every planet's
  pin-hole errors (tangential and radial, uniform in [-A, A]) and of both
  comprehensive mesh errors (amplitudes uniform in [0, A/4], phases uniform),
  every other error zero; A is fitted. The ratio 1/4 between mesh-error and
  pin-position tolerances is our assumption (a grade-6 gear, ISO 1328-1,
  against a typical carrier pin-hole position tolerance), stated, not a
  standard's.

Each fitted error is also given as a fraction of the planet bearing's
deflection under the nominal load, $\\delta_b = 2F_{ref}/k_p$ (the sun and ring
mesh forces on a planet add at its pin), so that it means something at any
torque.
"""

from collections.abc import Callable

import equinox as eqx
import numpy as np

from .._analysis.coefficients import load_sharing
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, solve_options
from .._system.errors import ErrorModel
from .._system.presets import paper_system
from .._system.registry import replace
from .._system.system import PlanetarySystem

#: The error hypotheses `paper_table` can fit (see the module docstring).
HYPOTHESES = ("pin", "ring_mesh", "tolerance")
TOLERANCE_SEED = 2019  # the draw of the "tolerance" hypothesis
MESH_TO_PIN = 0.25  # mesh-error amplitude tolerance / pin-position tolerance ("tolerance")

PAPER_TABLE_II = {6e-3: (1.058, 1.073), 9e-3: (1.092, 1.123)}  # t (m): (external, internal)


class TableII(eqx.Module):
    """Our Table II beside the paper's.

    **Fields:** `thickness` (2,), m; `external`, `internal` (2,), ours
    (max-based); `paper_external`, `paper_internal` (2,); `fitted_pin_error`
    (m), the one amplitude fitted to the t = 6 mm internal value (planet 1's
    tangential pin-hole error for `hypothesis="pin"`; also `fitted_error`);
    `fit_residual`; `mean_based_external`, `mean_based_internal` (2,);
    `hypothesis`; `bearing_deflection` (m), $2F_{ref}/k_p$ (`fitted_fraction`
    is the fitted amplitude over it).
    """

    thickness: np.ndarray
    external: np.ndarray
    internal: np.ndarray
    paper_external: np.ndarray
    paper_internal: np.ndarray
    mean_based_external: np.ndarray
    mean_based_internal: np.ndarray
    fitted_pin_error: float
    fit_residual: float
    hypothesis: str = eqx.field(static=True, default="pin")
    bearing_deflection: float = eqx.field(static=True, default=float("nan"))

    @property
    def fitted_error(self) -> float:
        """The fitted amplitude (m): pin error, ring-mesh error or tolerance A, per `hypothesis`."""
        return self.fitted_pin_error

    @property
    def fitted_fraction(self) -> float:
        """The fitted amplitude over the planet bearing's deflection under the nominal load."""
        return self.fitted_pin_error / self.bearing_deflection

    def format(self) -> str:
        lines = [
            "Load-sharing coefficients (max-based), ours beside Zhao et al. (2019) Table II",
            f"{'t (mm)':>7}{'external':>10}{'paper':>8}{'internal':>10}{'paper':>8}"
            f"{'mean-based ext/int':>22}",
        ]
        for i, t in enumerate(self.thickness):
            lines.append(
                f"{t * 1e3:7.0f}{self.external[i]:10.4f}{self.paper_external[i]:8.3f}"
                f"{self.internal[i]:10.4f}{self.paper_internal[i]:8.3f}"
                f"{self.mean_based_external[i]:12.4f}/{self.mean_based_internal[i]:.4f}"
            )
        what = {
            "pin": "planet-1 tangential pin-hole error",
            "ring_mesh": "planet-1 ring-mesh error (alone)",
            "tolerance": f"tolerance A of a random draw (seed {TOLERANCE_SEED})",
        }[self.hypothesis]
        lines.append(
            f"Fitted: {what} {self.fitted_pin_error * 1e6:.2f} um "
            f"(to the t = 6 mm internal value, residual {self.fit_residual:.1e}); the other three "
            "numbers are predictions."
        )
        if np.isfinite(self.bearing_deflection):
            lines.append(
                f"That is {self.fitted_fraction:.3f} of the planet bearing's deflection under the "
                f"nominal load ({self.bearing_deflection * 1e6:.1f} um)."
            )
        return "\n".join(lines)


def hypothesis_system(system: PlanetarySystem, hypothesis: str, amplitude) -> PlanetarySystem:
    """`system` with its errors set by `hypothesis` (one of `HYPOTHESES`) at `amplitude` (m)."""
    if hypothesis == "pin":
        return replace(system, pin_tangential=amplitude)
    n = system.n_planets
    zero = {
        k: np.zeros(n)
        for k in (
            "sun_mesh_error",
            "ring_mesh_error",
            "sun_mesh_error_phase",
            "ring_mesh_error_phase",
            "pin_radial",
            "pin_tangential",
        )
    }
    if hypothesis == "ring_mesh":
        ring = np.zeros(n)
        ring[0] = amplitude
        return eqx.tree_at(lambda s: s.errors, system, ErrorModel(**{**zero, "ring_mesh_error": ring}))
    if hypothesis == "tolerance":
        rng = np.random.default_rng(TOLERANCE_SEED)
        pattern = dict(
            pin_tangential=rng.uniform(-1.0, 1.0, n),
            pin_radial=rng.uniform(-1.0, 1.0, n),
            sun_mesh_error=MESH_TO_PIN * rng.uniform(0.0, 1.0, n),
            ring_mesh_error=MESH_TO_PIN * rng.uniform(0.0, 1.0, n),
            sun_mesh_error_phase=rng.uniform(0.0, 2 * np.pi, n),
            ring_mesh_error_phase=rng.uniform(0.0, 2 * np.pi, n),
        )
        scaled = {k: (v if k.endswith("phase") else amplitude * v) for k, v in pattern.items()}
        return eqx.tree_at(lambda s: s.errors, system, ErrorModel(**{**zero, **scaled}))
    raise ValueError(f"hypothesis={hypothesis!r} is invalid: it must be one of {list(HYPOTHESES)}.")


def bearing_deflection(system: PlanetarySystem) -> float:
    """$2F_{ref}/k_p$ (m): a planet bearing's deflection under the nominal sun and ring mesh forces."""
    g = system.gears
    f_ref = system.operating.input_torque / (system.n_planets * g.sun.base_radius)
    return float(2 * f_ref / system.dynamics.planet.bearing_stiffness)


def paper_table(
    system_factory: Callable[..., PlanetarySystem] | None = None,
    *,
    hypothesis: str = "pin",
    tol: float = 1e-5,
    max_iter: int = 8,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> TableII:
    """Reproduce Table II: fit one error amplitude to t = 6 mm internal, predict the rest.

    **Arguments:**

    - `system_factory`, a function of keyword overrides returning a system (default `paper_system`).
    - `hypothesis`, the error hypothesis fitted (`HYPOTHESES`; default `"pin"`).
    - `tol`, absolute tolerance on the fitted coefficient.
    - further keywords go to `load_sharing`.

    The fit is a secant iteration on the error amplitude (the coefficient is
    close to affine in it while the teeth stay in contact).

    **Returns:** a `TableII`.

    **Raises:** `ValueError` for an unknown `hypothesis`.
    """
    options = solve_options(method, periods, rigid_ring)
    if hypothesis not in HYPOTHESES:
        raise ValueError(f"hypothesis={hypothesis!r} is invalid: it must be one of {list(HYPOTHESES)}.")
    if system_factory is None:
        system_factory = paper_system
    systems = {t: system_factory(sleeve_thickness=t) for t in (6e-3, 9e-3)}

    def internal(e: float) -> float:
        ls = load_sharing(hypothesis_system(systems[6e-3], hypothesis, e), **options.keywords())
        return float(ls.internal)

    target = PAPER_TABLE_II[6e-3][1]
    e0, e1 = (20e-6, 100e-6) if hypothesis == "pin" else (2e-6, 10e-6)
    f0 = internal(e0) - target
    f1 = internal(e1) - target
    for _ in range(max_iter):
        if abs(f1) < tol:
            break
        e0, e1, f0 = e1, e1 - f1 * (e1 - e0) / (f1 - f0), f1
        f1 = internal(e1) - target
    rows = []
    for t in (6e-3, 9e-3):
        ls = load_sharing(hypothesis_system(systems[t], hypothesis, e1), **options.keywords())
        rows.append(
            [float(v) for v in (ls.external, ls.internal, ls.mean_based_external, ls.mean_based_internal)]
        )
    rows = np.asarray(rows)
    return TableII(
        thickness=np.array([6e-3, 9e-3]),
        external=rows[:, 0],
        internal=rows[:, 1],
        paper_external=np.array([PAPER_TABLE_II[t][0] for t in (6e-3, 9e-3)]),
        paper_internal=np.array([PAPER_TABLE_II[t][1] for t in (6e-3, 9e-3)]),
        mean_based_external=rows[:, 2],
        mean_based_internal=rows[:, 3],
        fitted_pin_error=float(e1),
        fit_residual=float(f1),
        hypothesis=hypothesis,
        bearing_deflection=bearing_deflection(systems[6e-3]),
    )
