"""Batch sweeps over designs: vmap in memory-bounded chunks, sharded over local devices and processes.

`sweep(system, {"sleeve_thickness": [...], "input_speed": [...]})` evaluates the
load-sharing coefficients on the Cartesian grid of the given values. Each
chunk of `chunk_size` designs is one call of two compiled programs (the last
chunk is padded): the designs' stiffness tables (pair tables and ring), then
their solves, which solve the designs side by side (`batch="vmap"`) or one
after another inside the program (`batch="map"`, `jax.lax.map`); with
several local devices the chunk is split across them (`jax.shard_map` over
a 1-D mesh of the design axis), each device taking its share. The two
programs compile side by side on a first call (`Chain`), and a table the swept values leave alone (the pair tables over
the sleeve, all three over an error or the speed; `varying_tables`) is
computed once a chunk and shared by its designs, so that what depends on it
alone stays outside the solves' loop.

Which batch pays depends on the machine. On a CPU the periodic solve is
arithmetic-bound (GEMMs over all segments) and a vmapped batch of solid-ring
designs factorises all their harmonic systems at once, which leaves the
caches: the batch costs about as much per design as one solve, while the
designs one after another in one program save the dispatch of every call
and share the work that does not depend on the swept values. On a GPU the
side-by-side batch is the point. `batch="auto"` (default) maps on CPUs and vmaps elsewhere. On one CPU
device the chunks themselves run side by side, `workers` calls at once from
their own host threads (default: the host's cores; `chunks.py`): one call
keeps one core busy, so that is where a CPU batch gains (docs/benchmarks.md,
sweep throughput).
Every value is checked first (the rules of `PARAMETERS`, then the stage's
own checks on each design): an invalid design is kept in the table with `STATUS.invalid_input` and its
reason, and a design whose solve fails keeps its status and NaN
coefficients; neither stops the sweep. Under `jax.distributed` the chunks
are shared out over the processes and the rows gathered on every process
(`processes.py`): the same call, the same table bit for bit.
"""

import csv
import dataclasses
import itertools
import time
from collections.abc import Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from .._analysis.evaluate import (
    check_names,
    design_tables,
    evaluate,
    join_tables,
    split_tables,
    varying_tables,
)
from .._core.program import Chain, program
from .._core.status import STATUS, status_code_array, status_codes, status_from_codes
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, SolveOptions, solve_options
from .._dynamics.steps import steps_per_period
from .._system.registry import PARAMETERS, check_value, get_parameter, replace_values, validate
from .._system.system import PlanetarySystem
from .chunks import CHUNK_SIZES, check_workers, default_chunk, fill_rows
from .processes import process_layout


class SweepTable(eqx.Module):
    """Result of `sweep`: one row per design.

    **Fields:** `params`, `outputs` (names, static); `values` (designs,
    params), SI; `coefficients` (designs, outputs), NaN where a design
    failed; `status`, a `jaxgear.STATUS` of shape (designs,) (compare with
    `table.status == jg.STATUS.successful`; `status_codes` gives the integers);
    `messages` (static tuple), the reason for every row that is not ok
    (the validation error for `STATUS.invalid_input`, the status's message
    otherwise; empty for ok rows); `elapsed` (s), `devices` (local devices
    used by each process), `processes` (the `jax.distributed` processes that
    shared the chunks; 1 without it), `batch` (`"map"` or `"vmap"`: how each
    chunk's designs were solved), `workers` (chunk calls in flight at once),
    `chunk_size` (designs per call, the last call padded).
    """

    params: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)
    values: np.ndarray
    coefficients: np.ndarray
    status: STATUS
    messages: tuple[str, ...] = eqx.field(static=True)
    elapsed: float = eqx.field(static=True)
    devices: int = eqx.field(static=True)
    processes: int = eqx.field(static=True, default=1)
    batch: str = eqx.field(static=True, default="vmap")
    workers: int = eqx.field(static=True, default=1)
    chunk_size: int = eqx.field(static=True, default=8)

    def column(self, name: str) -> np.ndarray:
        """A parameter's values or an output's coefficients, by name."""
        if name in self.params:
            return self.values[:, self.params.index(name)]
        return self.coefficients[:, self.outputs.index(name)]

    @property
    def status_codes(self) -> np.ndarray:
        """The integer code of every row's status (designs,)."""
        return status_codes(self.status)

    @property
    def ok(self) -> np.ndarray:
        """True for the rows whose solve succeeded (designs,)."""
        return self.status_codes == 0

    def to_csv(self, path) -> None:
        """Write the table as CSV (header: parameters, outputs, status, message)."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([*self.params, *self.outputs, "status", "message"])
            for i in range(self.values.shape[0]):
                w.writerow(
                    [
                        *(repr(float(v)) for v in self.values[i]),
                        *(repr(float(c)) for c in self.coefficients[i]),
                        int(self.status_codes[i]),
                        self.messages[i],
                    ]
                )

    def to_npz(self, path) -> None:
        """Write the table as NPZ (arrays `values`, `coefficients`, `status`, `params`, `outputs`, `messages`)."""
        np.savez(
            path,
            values=self.values,
            coefficients=self.coefficients,
            status=self.status_codes,
            params=np.array(self.params),
            outputs=np.array(self.outputs),
            messages=np.array(self.messages),
        )


BATCHES = ("auto", "map", "vmap")


def batch_kind(batch: str, devices) -> str:
    """`"map"` or `"vmap"` for `batch` (`"auto"`: map on CPUs, vmap on other devices)."""
    if batch not in BATCHES:
        raise ValueError(f"batch={batch!r} is invalid: it must be one of {list(BATCHES)}.")
    if batch == "auto":
        return "map" if all(d.platform == "cpu" for d in devices) else "vmap"
    return batch


def _batched(fn, batch, mesh):
    # `fn(shared, *xs)` over the chunk's leading axis of each of `xs`, `shared` the same for
    # every design: mapped or vmapped, and with a mesh each device its share of the chunk.
    def block(shared, *xs):
        if batch == "map":
            return jax.lax.map(lambda x: fn(shared, *x), xs)
        return jax.vmap(fn, in_axes=(None,) + (0,) * len(xs))(shared, *xs)

    if mesh is None:
        return block
    spec = PartitionSpec("design")

    def sharded(shared, *xs):
        # check_vma off: the solves' loops start from constants (the same on every device)
        # and carry per-design values, which the varying-axes check would have us cast.
        return jax.shard_map(
            block, mesh=mesh, in_specs=(PartitionSpec(),) + (spec,) * len(xs), out_specs=spec, check_vma=False
        )(shared, *xs)

    return sharded


@program
def _chunk_tables(system, values, params, outputs, options, batch, mesh, varying):
    """The chunk's stiffness tables, `(shared, moving)` (`split_tables`): those that do not move
    with the swept values once, the others per design (`outputs` unused: `_chunk_solve`'s arguments)."""
    shared, _ = split_tables(design_tables(system, values[0], params, options.rigid_ring), varying)

    def moving(_, v):
        return split_tables(design_tables(system, v, params, options.rigid_ring), varying)[1]

    return shared, _batched(moving, batch, mesh)((), values)


@program
def _chunk_solve(system, values, params, outputs, options, batch, mesh, varying, tables):
    """Coefficients and status codes of every design of the chunk, its stiffness tables given."""

    def one(shared, v, moving):
        c, status = evaluate(system, v, params, outputs, options, join_tables(shared, moving))
        ok = status == STATUS.successful
        c = jnp.where(ok & jnp.isfinite(c), c, jnp.nan)
        status = STATUS.where(jnp.all(jnp.isfinite(c)) | ~ok, status, STATUS.nonfinite)
        return c, status_code_array(status)

    shared, moving = tables
    return _batched(one, batch, mesh)(shared, values, moving)


def sweep(
    system: PlanetarySystem,
    axes: Mapping[str, Any],
    *,
    outputs: str | Sequence[str] = ("external", "internal"),
    chunk_size: int | None = None,
    devices=None,
    batch: str = "auto",
    workers: int | None = None,
    progress: bool | None = None,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> SweepTable:
    """Load-sharing coefficients on the Cartesian grid of named parameter values.

    **Arguments:**

    - `system`: the base `PlanetarySystem`.
    - `axes`: `{name: values}`, names of `jaxgear.PARAMETERS`, each with a
      1-D sequence of values (SI units), e.g. `{"sleeve_thickness":
      np.linspace(4e-3, 12e-3, 16)}`; the grid is their product, the last
      name varying fastest.
    - `outputs`: `LoadSharing` coefficient names (default max-based both meshes).
    - `chunk_size`: designs per call (rounded up to a multiple of the device
      count). Default: 8 for a vmapped chunk (its memory grows with it); for a
      mapped chunk the one of 8, 16, 32 whose calls end soonest on `workers`
      threads (`chunks.default_chunk`: 64 designs on two cores go in two
      chunks of 32); 8 under `jax.distributed`, where every process must cut
      the same chunks.
    - `devices`: local devices to shard each chunk over (default all local
      devices). Under `jax.distributed` each process takes every P-th chunk
      and every process returns the whole table.
    - `batch`: how a chunk's designs are solved: `"vmap"` side by side,
      `"map"` one after another in one compiled program, `"auto"` (default)
      map on CPUs, vmap on GPUs (see the module notes; the coefficients are
      the same to rounding).
    - `workers`: chunk calls in flight at once, each from its own host
      thread (default: the host's cores on one CPU device, else 1; see
      `chunks.py`). On a CPU the chunks then run side by side on the cores,
      with the same numbers bit for bit; memory grows to `workers` chunks.
    - `progress`: print a line per chunk to stderr; default on when there are
      more than 4 chunks.
    - `method`, `periods`, `rigid_ring`: as `load_sharing`'s (default the
      periodic orbit with its default settings).

    **Returns:** a `SweepTable`.

    **Raises:** `ValueError` for unknown names, empty value lists, a bad
    `chunk_size` or `workers` (invalid parameter values become rows with
    `STATUS.invalid_input`, not errors).
    """
    if not isinstance(axes, Mapping):
        raise ValueError(
            f"axes={axes!r} is invalid: it must be a mapping {{name: values}}, e.g. "
            '{"sleeve_thickness": [4e-3, 6e-3]}.'
        )
    axes = dict(axes)
    options = solve_options(method, periods, rigid_ring)
    if not axes:
        raise ValueError(f"sweep: name at least one parameter to sweep, from {sorted(PARAMETERS)}.")
    params, outputs = check_names(tuple(axes), outputs)
    if chunk_size is not None and (isinstance(chunk_size, bool) or int(chunk_size) < 1):
        raise ValueError(f"chunk_size={chunk_size!r} is invalid: it must be an integer >= 1 (or None).")
    devices = list(jax.local_devices()) if devices is None else list(devices)
    kind = batch_kind(batch, devices)
    workers = check_workers(workers, devices)
    axis_values = {}
    for name, vals in axes.items():
        arr = np.atleast_1d(np.asarray(vals, dtype=np.float64))
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(
                f"{name}: the sweep values must be a non-empty 1-D sequence, got shape {arr.shape}."
            )
        axis_values[name] = arr
    grid = np.array(list(itertools.product(*axis_values.values())), dtype=np.float64)
    n_designs = grid.shape[0]

    # Invalid values are marked, and evaluated at the base value (then masked).
    messages = [""] * n_designs
    compute = grid.copy()
    for j, name in enumerate(params):
        base = float(np.asarray(get_parameter(system, name)))
        for i in range(n_designs):
            try:
                check_value(name, grid[i, j])
            except ValueError as err:
                messages[i] = (messages[i] + "; " if messages[i] else "") + str(err)
                compute[i, j] = base
    # A design whose values each pass their rule may still break the stage's own checks (a
    # sleeve thicker than the rim): each is built and checked, only the parts it changes.
    # Each design's steps per mesh period (`jaxgear/_dynamics/steps.py`), unless the method fixes
    # them: a chunk takes its slowest design's, so a slow speed in a sweep is resolved too.
    method_given = options.method
    steps = np.full(n_designs, method_given.steps_per_period or 0, dtype=np.int64)
    for i in range(n_designs):
        design = system
        if not messages[i]:
            try:
                design = replace_values(system, params, grid[i])
                validate(design, like=system)
            except ValueError as err:
                messages[i] = str(err)
        if messages[i]:
            compute[i] = [float(np.asarray(get_parameter(system, name))) for name in params]
            design = system
        if method_given.steps_per_period is None:
            steps[i] = steps_per_period(design)

    n_dev = len(devices)
    _, count = process_layout()
    if chunk_size is None:
        chunk_size = default_chunk(n_designs, workers, kind, n_dev) if count == 1 else CHUNK_SIZES[0]
    chunk = int(np.ceil(int(chunk_size) / n_dev) * n_dev)
    n_chunks = int(np.ceil(n_designs / chunk))
    if progress is None:
        progress = n_chunks > 4
    options = options.with_fundamental(system)
    mesh = Mesh(np.array(devices), ("design",)) if n_dev > 1 else None
    sharding = NamedSharding(mesh, PartitionSpec("design")) if mesh is not None else None

    coef = np.full((n_designs, len(outputs)), np.nan)
    status = np.zeros(n_designs, dtype=np.int64)
    start = time.perf_counter()

    # The rows laid out by step count: each count's designs in chunks of their own (the last
    # padded with its final design), so a design's numbers do not depend on its neighbours.
    order: list[int] = []
    chunk_steps: list[int] = []
    for n_steps in sorted(set(steps.tolist())):
        rows = np.flatnonzero(steps == n_steps).tolist()
        rows += rows[-1:] * (-len(rows) % chunk)
        order += rows
        chunk_steps += [n_steps] * (len(rows) // chunk)
    layout = np.asarray(order)
    first = np.zeros(layout.size, dtype=bool)  # each design's own row, not its padding
    first[np.unique(layout, return_index=True)[1]] = True

    def inputs(k):
        block = jnp.asarray(compute[layout[k * chunk : (k + 1) * chunk]])
        if sharding is not None:
            block = jax.device_put(block, sharding)
        return (system, block, params, outputs, chunk_options(chunk_steps[k]), kind, mesh, varying)

    def chunk_options(n_steps) -> SolveOptions:
        return options._replace(method=dataclasses.replace(method_given, steps_per_period=n_steps))

    # The chunk as two programs, the designs' stiffness tables and then their solves, which
    # compile side by side on a first call (`Chain`). A table the swept values leave alone
    # is computed once and shared by the chunk's designs (inside the solves' loop, what
    # depends on it alone is then computed once too).
    varying = varying_tables(system, params)
    place = None
    if mesh is not None:
        replicated = NamedSharding(mesh, PartitionSpec())
        place = lambda t: (jax.device_put(t[0], replicated), jax.device_put(t[1], sharding))  # noqa: E731
    chunk_program = Chain(_chunk_tables, _chunk_solve, place)
    laid_coef, laid_status = fill_rows(
        chunk_program,
        inputs,
        (np.full((layout.size, len(outputs)), np.nan), np.zeros(layout.size, dtype=np.int64)),
        chunk,
        workers,
        ("sweep", "designs") if progress else None,
        start,
        variant=lambda args: args[4],  # the chunk's keywords: its steps per mesh period
        counted=first,
    )
    coef[layout], status[layout] = laid_coef, laid_status  # a padded row repeats its design's
    for i, m in enumerate(messages):
        if m:
            status[i] = status_codes(STATUS.invalid_input)
            coef[i] = np.nan
    item = status_from_codes(status)
    words = {int(c): str(STATUS[status_from_codes(int(c))]) for c in set(status.tolist())}
    messages = [m if m else ("" if code == 0 else words[int(code)]) for m, code in zip(messages, status)]
    elapsed = time.perf_counter() - start
    return SweepTable(
        params, outputs, grid, coef, item, tuple(messages), elapsed, n_dev, count, kind, workers, chunk
    )
