"""Shared by the commands: the output folder (written only on success), progress lines, unit helpers, setup."""

import decimal
import importlib
import os
import pathlib
import shutil
import sys
import tempfile
import time

import jax
import matplotlib
import numpy as np

from jaxgear import enable_compilation_cache, plots


class SolveFailed(Exception):
    pass


def setup(cache: bool) -> None:

    if cache:
        # Runtime checks in compiled programs (equinox's error_if, used by diffrax on
        # its step grids and save times) are host callbacks, which JAX's persistent
        # cache does not store; as NaN they are storable, and a failed check shows as
        # a non-finite state in the result's status.
        os.environ.setdefault("EQX_ON_ERROR", "nan")
        errors_as_nan()

    matplotlib.use("Agg")  # files only, no display needed

    jax.config.update("jax_enable_x64", True)
    # A cache folder the caller set already (JAX_COMPILATION_CACHE_DIR, or jax.config in a
    # process that calls main()) is kept: theirs wins over ours.
    configured = getattr(jax.config, "jax_compilation_cache_dir", None)
    if cache and not configured and os.environ.get("JAXGEAR_NO_CACHE", "") in ("", "0"):
        # jaxgear owns this process: compiled solves are kept for the next run.

        enable_compilation_cache()


def errors_as_nan() -> None:
    # Equinox reads EQX_ON_ERROR once, when it is imported, and `jaxgear.cli` is only
    # reached through `import jaxgear`, which imports equinox: the variable set above
    # comes too late for this process (it still reaches the processes we start). Without
    # this, no solve of the command line was stored in the cache: its periodic program
    # held diffrax's step-grid checks as callbacks (measured: the main job took 29 s with
    # the cache filled). equinox has no public setter, so its module value is set here,
    # where it exists and the user has not asked for another mode;
    # tests/test_cli.py checks that the periodic solve is stored.

    errors = importlib.import_module("equinox._errors")
    if os.environ.get("EQX_ON_ERROR") == "nan" and getattr(errors, "EQX_ON_ERROR", None) == "raise":
        setattr(errors, "EQX_ON_ERROR", "nan")


class Output:
    """Files of one command: written to a staging folder, moved into `--out` only on success."""

    def __init__(self, out: pathlib.Path):
        self.out = out
        self._stage = pathlib.Path(tempfile.mkdtemp(prefix=".jaxgear-"))
        self.names: list[str] = []

    def path(self, name: str) -> pathlib.Path:
        self.names.append(name)
        return self._stage / name

    def figure(self, ax, name: str) -> None:

        plots.save(ax, self.path(name))

    def csv(self, name: str, header: list[str], rows) -> None:
        with open(self.path(name), "w") as fh:
            fh.write(",".join(header) + "\n")
            for row in rows:
                fh.write(",".join(repr(float(v)) for v in row) + "\n")

    def commit(self) -> list[str]:
        self.out.mkdir(parents=True, exist_ok=True)
        written = []
        for name in self.names:
            target = self.out / name
            shutil.move(str(self._stage / name), target)
            written.append(str(target))
        self.discard()
        return written

    def discard(self) -> None:
        shutil.rmtree(self._stage, ignore_errors=True)


def progress_line(message: str) -> None:
    print(f"[jaxgear {time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def as_floats(x):

    a = np.asarray(x, dtype=float)
    return a.tolist()


def to_host(tree):
    """`tree` with its arrays on the host (NumPy): iterating or reducing a device array
    compiles a program of its own (`unstack`, `reduce_min`, ...) in every process."""

    return jax.tree.map(lambda x: np.asarray(x) if isinstance(x, jax.Array) else x, tree)


def to_mm(x) -> float:
    return float(x) * 1e3


def mm_to_m(x: float) -> float:
    # A decimal shift, as in design files: 18 mm is 18e-3 m exactly (18 * 1e-3 is not), so the
    # same bounds typed here and in Python give the same compiled program and the same numbers.

    return float(decimal.Decimal(repr(float(x))).scaleb(-3))
