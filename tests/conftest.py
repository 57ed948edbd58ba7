import os
import pathlib

# Runtime checks inside compiled programs (equinox's error_if, which diffrax uses to
# check its step grids) are host callbacks, and JAX does not store programs with host
# callbacks in its persistent cache. As NaN instead (a failed check then shows as a
# non-finite state, which every jaxgear result reports in its status), the suite's
# compiled solves are shared by all its processes. Read by equinox at import.
os.environ.setdefault("EQX_ON_ERROR", "nan")

import jax  # noqa: E402
import pytest

jax.config.update("jax_enable_x64", True)
# Compile time dominates the suite: keep compiled programs between runs, and
# let the notebook kernels and subprocesses the tests start share the cache. Every
# program is stored, the small op-by-op ones too (each test module starts from
# cleared caches, below): the default tier 281 s -> 249 s on two cores.
_cache = os.environ.get(
    "JAXGEAR_JAX_CACHE", str(pathlib.Path(__file__).resolve().parent.parent / ".jax_cache")
)
jax.config.update("jax_compilation_cache_dir", _cache)
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", _cache)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")


@pytest.fixture(scope="session")
def paper():
    import jaxgear as jg

    return jg.paper_system()


# A worker keeps its traced and compiled programs from module to module (later modules
# reuse them: the default tier 296 s -> 264 s on two cores from an empty persistent cache,
# the largest worker 2.0 -> 3.0 GB), until it holds more than this; then it drops them (the
# persistent cache keeps the compiled ones on disk).
_KEEP_PROGRAMS_BYTES = 6 * 2**30


def _resident_bytes() -> int | None:
    try:  # Linux: resident pages, the second field
        return int(pathlib.Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        return None


@pytest.fixture(scope="module", autouse=True)
def _release_compiled_programs():
    yield
    rss = _resident_bytes()
    if rss is None or rss > _KEEP_PROGRAMS_BYTES:
        jax.clear_caches()


# The command line turns on the user's compilation cache; under the tests it keeps
# the suite's own (above).
os.environ["JAXGEAR_NO_CACHE"] = "1"
