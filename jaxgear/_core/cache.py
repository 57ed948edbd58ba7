"""JAX's persistent compilation cache, in the user's cache directory (opt-in for library users)."""

import os
import pathlib

import jax
import platformdirs


def default_cache_dir() -> pathlib.Path:
    """`<user cache dir>/jaxgear/jax` (platformdirs: e.g. `~/.cache/jaxgear/jax` on Linux)."""
    return pathlib.Path(platformdirs.user_cache_dir("jaxgear")) / "jax"


def enable_compilation_cache(
    path: str | os.PathLike | None = None, *, min_compile_time_secs: float = 0.0
) -> pathlib.Path:
    """Turn on JAX's persistent compilation cache, so a new process reuses compiled solves.

    A first `load_sharing` compiles for tens of seconds; with the cache filled a
    new process loads the compiled program from disk instead. This sets global
    JAX configuration, so the library never calls it on import: call it once at
    the top of a script (the `jaxgear` command line does, unless `--no-cache` or
    `JAXGEAR_NO_CACHE=1`).

    JAX does not store a program that holds host callbacks, and equinox's
    runtime checks (`eqx.error_if`, which diffrax uses to check its step grids)
    are host callbacks by default; so the solves are stored only when the
    environment has `EQX_ON_ERROR=nan` (read by equinox when it is imported,
    so set it before `import jaxgear`). A failed check then gives NaN, which
    every jaxgear result reports as `STATUS.nonfinite`. The command line sets it.

    **Arguments:**

    - `path`: the cache folder (default `default_cache_dir()`); created if missing.
    - `min_compile_time_secs`: programs that compile faster than this are not stored
      (default 0: every program, the small op-by-op ones too; a cache hit costs
      milliseconds, and the command line's main job with the cache filled starts about a
      quarter sooner than with JAX's own threshold of 0.5 s).

    **Returns:** the cache folder.
    """
    folder = pathlib.Path(path) if path is not None else default_cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(min_compile_time_secs))
    return folder
