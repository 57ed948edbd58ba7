"""The paper's Table II: load-sharing coefficients for sleeve thicknesses of 6 and 9 mm.

Zhao et al. (2019) do not state their error magnitudes, number of planets,
speed or torque, so their numbers cannot be matched by construction. We
keep every other assumption of the preset (`PAPER_ASSUMPTIONS`) and fit the
one unknown that drives unequal sharing, planet 1's tangential pin-hole
error, to the t = 6 mm internal coefficient; the t = 6 mm external and both
t = 9 mm coefficients are then predictions, not fits.
"""

from collections.abc import Callable

import equinox as eqx
import numpy as np

from .._system.presets import paper_system
from .._system.system import PlanetarySystem
from .coefficients import load_sharing

PAPER_TABLE_II = {6e-3: (1.058, 1.073), 9e-3: (1.092, 1.123)}  # t (m): (external, internal)


class TableII(eqx.Module):
    """Our Table II beside the paper's.

    **Fields:** `thickness` (2,), m; `external`, `internal` (2,), ours
    (max-based); `paper_external`, `paper_internal` (2,); `fitted_pin_error`
    (m), planet 1's tangential pin-hole error fitted to the t = 6 mm internal
    value; `fit_residual`; `mean_based_external`, `mean_based_internal` (2,).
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
        lines.append(
            f"Fitted: planet-1 tangential pin-hole error {self.fitted_pin_error * 1e6:.1f} um "
            f"(to the t = 6 mm internal value, residual {self.fit_residual:.1e}); the other three "
            "numbers are predictions."
        )
        return "\n".join(lines)


def _internal(system_factory: Callable[..., PlanetarySystem], e: float, thickness: float, **kw) -> float:
    return float(
        load_sharing(system_factory(sleeve_thickness=thickness, pin_tangential_error=e), **kw).internal
    )


def paper_table(
    system_factory: Callable[..., PlanetarySystem] | None = None,
    *,
    tol: float = 1e-5,
    max_iter: int = 8,
    **load_sharing_kwargs,
) -> TableII:
    """Reproduce Table II: fit the pin error to t = 6 mm internal, predict the rest.

    **Arguments:**

    - `system_factory`, a function of keyword overrides returning a system (default `paper_system`).
    - `tol`, absolute tolerance on the fitted coefficient.
    - further keywords go to `load_sharing`.

    The fit is a secant iteration on the error amplitude (the coefficient is
    close to affine in it while the teeth stay in contact).

    **Returns:** a `TableII`.
    """
    if system_factory is None:
        system_factory = paper_system
    target = PAPER_TABLE_II[6e-3][1]
    e0, e1 = 20e-6, 100e-6
    f0 = _internal(system_factory, e0, 6e-3, **load_sharing_kwargs) - target
    f1 = _internal(system_factory, e1, 6e-3, **load_sharing_kwargs) - target
    for _ in range(max_iter):
        if abs(f1) < tol:
            break
        e0, e1, f0 = e1, e1 - f1 * (e1 - e0) / (f1 - f0), f1
        f1 = _internal(system_factory, e1, 6e-3, **load_sharing_kwargs) - target
    rows = []
    for t in (6e-3, 9e-3):
        ls = load_sharing(system_factory(sleeve_thickness=t, pin_tangential_error=e1), **load_sharing_kwargs)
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
    )
