"""Tolerance studies: load sharing over manufacturing tolerances by Monte Carlo, and a robust objective.

Each `Tolerance` is the distribution of one `ErrorModel` field's deviation
from the system's value: uniform on $[-a, a]$ or normal with standard
deviation $\\sigma$ (e.g. from an ISO 1328 accuracy grade or a carrier
position tolerance given by the user), drawn independently for every planet
and harmonic of a per-planet field. Amplitudes (mesh errors, run-outs) are
taken as $|{\\rm nominal} + {\\rm deviation}|$, so every sample is a valid
error model; phases and signed errors are nominal + deviation.

`tolerance_study` evaluates `n_samples` draws in vmapped, jitted chunks of
`chunk_size` (memory-bounded) and summarises each coefficient: mean,
standard deviation, 95th and 99th percentiles, maximum and the Monte Carlo
standard error of the mean, $s/\\sqrt{n}$. The same key gives the same
numbers. A failed sample keeps its status and NaN coefficients; the
summaries are over the successful ones. Under `jax.distributed` the chunks
are shared out over the processes (`processes.py`), with the same result.

`robust_coefficient` is the same study as a pure function of the system, for
`jax.grad` / `jax.jacfwd` (e.g. with respect to the sleeve thickness, with
common random numbers): its quantile is the Harrell–Davis estimator (F. E.
Harrell and C. E. Davis, "A new distribution-free quantile estimator",
Biometrika 69(3), 1982), a Beta-weighted sum of all order statistics, which
is continuous where samples change order.
"""

import time
from collections.abc import Sequence
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._analysis.coefficients import load_sharing
from .._analysis.evaluate import check_names
from .._core.program import program
from .._core.status import STATUS, status_code_array, status_codes, status_from_codes
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, SolveOptions, solve_options
from .._system.errors import AMPLITUDES, MESH_ERRORS, PER_PLANET, PINS, ErrorModel, table_shape
from .._system.system import PlanetarySystem
from .chunks import check_workers, fill_rows

#: Per-planet fields drawn as (n_planets,); mesh errors as (n_planets, harmonics).
_PER_PLANET = PER_PLANET + PINS


class Tolerance(eqx.Module):
    """The distribution of one `ErrorModel` field's deviation.

    **Arguments:** `field`, an `ErrorModel` field name (e.g. `"pin_tangential"`,
    `"ring_mesh_error"`); `distribution`, `"uniform"` (on $[-w, w]$) or
    `"normal"` (standard deviation $w$); `width` $w$ (m or rad, > 0).
    """

    field: str = eqx.field(static=True)
    distribution: Literal["uniform", "normal"] = eqx.field(static=True)
    width: float = eqx.field(static=True)

    def __check_init__(self):
        if self.field not in ErrorModel.__dataclass_fields__:
            raise ValueError(
                f"field={self.field!r} is invalid: it must be an ErrorModel field, one of "
                f"{sorted(ErrorModel.__dataclass_fields__)}."
            )
        if self.distribution not in ("uniform", "normal"):
            raise ValueError(
                f"distribution={self.distribution!r} is invalid: it must be 'uniform' or 'normal'."
            )
        if not (np.isfinite(self.width) and self.width >= 0):
            raise ValueError(f"width={self.width!r} is invalid: it must be finite and >= 0.")

    @staticmethod
    def uniform(field: str, half_width: float) -> "Tolerance":
        """Deviation of `field` uniform on [-half_width, half_width]."""
        return Tolerance(field, "uniform", float(half_width))

    @staticmethod
    def normal(field: str, std: float) -> "Tolerance":
        """Deviation of `field` normal with standard deviation `std`."""
        return Tolerance(field, "normal", float(std))


def _field_shape(system: PlanetarySystem, field: str) -> tuple[int, ...]:
    if field in MESH_ERRORS:
        return (system.n_planets, table_shape(getattr(system.errors, field))[1])
    if field in _PER_PLANET:
        return (system.n_planets,)
    return ()


def _check_tolerances(system, tolerances) -> tuple[Tolerance, ...]:
    tolerances = tuple(tolerances)
    if not all(isinstance(t, Tolerance) for t in tolerances):
        raise ValueError(f"tolerances={tolerances!r} is invalid: it must be a sequence of jaxgear.Tolerance.")
    fields = [t.field for t in tolerances]
    if len(set(fields)) != len(fields):
        raise ValueError(f"tolerances name the fields {fields}, which is invalid: each field at most once.")
    return tolerances


def draw_tolerances(
    system: PlanetarySystem, tolerances: Sequence[Tolerance], n_samples: int, key
) -> dict[str, jax.Array]:
    """The sampled values of every toleranced field: `{field: (n_samples, *shape)}` (SI)."""
    out = {}
    for i, tol in enumerate(_check_tolerances(system, tolerances)):
        shape = (int(n_samples), *_field_shape(system, tol.field))
        k = jax.random.fold_in(key, i)
        unit = (
            jax.random.uniform(k, shape, minval=-1.0, maxval=1.0, dtype=jnp.result_type(float))
            if tol.distribution == "uniform"
            else jax.random.normal(k, shape, dtype=jnp.result_type(float))
        )
        nominal = jnp.broadcast_to(
            jnp.reshape(getattr(system.errors, tol.field), _nominal_shape(system, tol.field)), shape[1:]
        )
        value = nominal + tol.width * unit
        out[tol.field] = jnp.abs(value) if tol.field in AMPLITUDES else value
    return out


def _nominal_shape(system, field):
    value = getattr(system.errors, field)
    return table_shape(value) if field in MESH_ERRORS else jnp.shape(value)


def with_errors(system: PlanetarySystem, values: dict) -> PlanetarySystem:
    """`system` with the `ErrorModel` fields in `values` replaced (may be traced)."""
    names = tuple(values)
    return eqx.tree_at(lambda s: tuple(getattr(s.errors, n) for n in names), system, tuple(values.values()))


def _settings(system, tolerances, options: SolveOptions) -> SolveOptions:
    # The fundamental period with every toleranced run-out present.
    probe = with_errors(
        system,
        {
            t.field: jnp.abs(getattr(system.errors, t.field)) + t.width
            for t in tolerances
            if "eccentricity" in t.field
        },
    )
    return options.with_fundamental(probe)


def _one(system, values, outputs, options):
    ls = load_sharing(with_errors(system, values), **options.keywords())
    c = jnp.stack([getattr(ls, o) for o in outputs])
    ok = ls.status == STATUS.successful
    status = STATUS.where(jnp.all(jnp.isfinite(c)) | ~ok, ls.status, STATUS.nonfinite)
    return jnp.where(ok & jnp.isfinite(c), c, jnp.nan), status_code_array(status)


@program
def _chunk(system, values, outputs, options):
    return jax.vmap(lambda v: _one(system, v, outputs, options))(values)


class ToleranceStudy(eqx.Module):
    """Result of `tolerance_study`.

    **Fields:** `outputs` (names); `samples` (n, outputs), the coefficients
    of every draw (NaN where it failed); `status` (n,), a `jaxgear.STATUS`;
    `drawn`, `{field: (n, *shape)}`, the sampled errors (SI); `mean`, `std`,
    `p95`, `p99`, `max`, `standard_error` (outputs,), over the successful
    samples; `n_ok`; `elapsed` (s).
    """

    outputs: tuple[str, ...] = eqx.field(static=True)
    samples: np.ndarray
    status: STATUS
    drawn: dict
    mean: np.ndarray
    std: np.ndarray
    p95: np.ndarray
    p99: np.ndarray
    max: np.ndarray
    standard_error: np.ndarray
    n_ok: int = eqx.field(static=True)
    elapsed: float = eqx.field(static=True)

    def summary(self) -> str:
        """A table of the summaries, one row per coefficient."""
        head = f"{'coefficient':<22}{'mean':>10}{'std':>10}{'p95':>10}{'p99':>10}{'max':>10}{'s.e.':>10}"
        rows = [head]
        for i, o in enumerate(self.outputs):
            rows.append(
                f"{o:<22}{self.mean[i]:10.5f}{self.std[i]:10.5f}{self.p95[i]:10.5f}"
                f"{self.p99[i]:10.5f}{self.max[i]:10.5f}{self.standard_error[i]:10.2e}"
            )
        rows.append(f"({self.n_ok} of {self.samples.shape[0]} samples successful)")
        return "\n".join(rows)


def tolerance_study(
    system: PlanetarySystem,
    tolerances: Sequence[Tolerance],
    n_samples: int,
    key,
    *,
    outputs: str | Sequence[str] = ("external", "internal"),
    chunk_size: int = 64,
    workers: int | None = None,
    progress: bool | None = None,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> ToleranceStudy:
    """Monte Carlo load sharing over manufacturing tolerances.

    **Arguments:**

    - `system`: the nominal `PlanetarySystem` (its errors are the nominal values).
    - `tolerances`: `Tolerance`s (`Tolerance.uniform`, `Tolerance.normal`), each field at most once.
    - `n_samples`: number of draws (>= 1).
    - `key`: a `jax.random` key; the same key gives the same numbers.
    - `outputs`: `LoadSharing` coefficient names.
    - `chunk_size`: samples per vmapped call (memory bound); the last chunk is padded.
    - `workers`: chunk calls in flight at once, as in `sweep` (default: the
      host's cores on a one-device CPU, else 1); the same numbers bit for bit.
    - `progress`: a line per chunk on stderr (default: more than 4 chunks).
    - other keywords go to `load_sharing` (e.g. `method=jaxgear.Periodic(steps_per_period=64)`).

    **Returns:** a `ToleranceStudy`.
    """
    options = solve_options(method, periods, rigid_ring, system)
    start = time.perf_counter()
    tolerances = _check_tolerances(system, tolerances)
    _, outputs = check_names((), outputs)
    n = int(n_samples)
    if n < 1:
        raise ValueError(f"n_samples={n_samples!r} is invalid: it must be >= 1.")
    if int(chunk_size) < 1:
        raise ValueError(f"chunk_size={chunk_size!r} is invalid: it must be >= 1.")
    chunk = min(int(chunk_size), n)
    workers = check_workers(workers, jax.local_devices())
    options = _settings(system, tolerances, options)
    drawn = draw_tolerances(system, tolerances, n, key)
    progress = -(-n // chunk) > 4 if progress is None else progress
    coef, codes = evaluate_draws(system, drawn, outputs, options, chunk, progress, start, workers)
    ok = codes == status_codes(STATUS.successful)
    good = coef[ok]
    if good.shape[0]:
        mean, std = (
            good.mean(axis=0),
            good.std(axis=0, ddof=1) if good.shape[0] > 1 else np.zeros(len(outputs)),
        )
        p95, p99 = np.quantile(good, 0.95, axis=0), np.quantile(good, 0.99, axis=0)
        top = good.max(axis=0)
    else:
        mean = std = p95 = p99 = top = np.full(len(outputs), np.nan)
    se = std / np.sqrt(max(good.shape[0], 1))
    return ToleranceStudy(
        outputs,
        coef,
        status_from_codes(codes),
        {k: np.asarray(v) for k, v in drawn.items()},
        mean,
        std,
        p95,
        p99,
        top,
        se,
        int(ok.sum()),
        time.perf_counter() - start,
    )


def evaluate_draws(system, drawn, outputs, options, chunk, progress=False, start=None, workers=1):
    """The coefficients `(n, outputs)` (NaN where a draw failed) and status codes `(n,)` of the draws `drawn`.

    Chunks of `chunk` draws (the last padded with the last draw), each one
    vmapped, jitted call, `workers` calls at once; under `jax.distributed`
    each process evaluates every P-th chunk and the rows are gathered on
    every process (`chunks.fill_rows`).
    """
    n = next(iter(drawn.values())).shape[0]
    coef = np.full((n, len(outputs)), np.nan)
    codes = np.zeros(n, dtype=np.int32)

    def inputs(c):
        idx = np.minimum(np.arange(c * chunk, (c + 1) * chunk), n - 1)  # pad with the last sample
        return (system, {k: v[idx] for k, v in drawn.items()}, outputs, options)

    label = ("tolerance_study", "samples") if progress else None
    return fill_rows(_chunk, inputs, (coef, codes), chunk, workers, label, start)


def harrell_davis(x, q: float):
    """The Harrell–Davis estimate of the `q` quantile of the samples `x` (n,): smooth in `x`."""
    n = x.shape[0]
    a, b = q * (n + 1), (1 - q) * (n + 1)
    edges = jnp.arange(n + 1, dtype=x.dtype) / n
    w = jnp.diff(jax.scipy.special.betainc(a, b, edges))
    return jnp.sum(w * jnp.sort(x))


def robust_coefficient(
    system: PlanetarySystem,
    tolerances: Sequence[Tolerance],
    n_samples: int,
    key,
    *,
    q: float = 0.95,
    output: str = "internal",
    chunk_size: int = 64,
    fundamental: int | None = None,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
):
    """The `q` quantile of `output` over the tolerance distribution: a pure, differentiable function of `system`.

    The draws depend on `key` and the tolerances only (common random numbers:
    a derivative with respect to a design parameter moves every sample with
    it). Harrell–Davis quantile (module docstring); samples evaluated by
    `jax.lax.map` in vmapped chunks of `chunk_size`. Give `fundamental` when
    `system` is traced (as for `load_sharing`); forward mode
    (`adjoint="forward"` with `jax.jacfwd`) is the cheap derivative for one
    design parameter.
    """
    options = solve_options(method, periods, rigid_ring, system)
    tolerances = _check_tolerances(system, tolerances)
    _, (output,) = check_names((), (output,))
    if not 0.0 < float(q) < 1.0:
        raise ValueError(f"q={q!r} is invalid: it must be in (0, 1).")
    if fundamental is not None:
        options = options._replace(fundamental=int(fundamental))
    options = _settings(system, tolerances, options)
    drawn = draw_tolerances(system, tolerances, int(n_samples), key)

    def one(values):
        ls = load_sharing(with_errors(system, values), **options.keywords())
        return getattr(ls, output)

    samples = jax.lax.map(one, drawn, batch_size=min(int(chunk_size), int(n_samples)))
    return harrell_davis(samples, float(q))
