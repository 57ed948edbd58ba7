import os
import pathlib

import jax
import pytest

jax.config.update("jax_enable_x64", True)
# Compile time dominates the suite: keep compiled programs between runs.
_cache = pathlib.Path(__file__).resolve().parent.parent / ".jax_cache"
jax.config.update("jax_compilation_cache_dir", os.environ.get("JAXGEAR_JAX_CACHE", str(_cache)))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


@pytest.fixture(scope="session")
def paper():
    import jaxgear as jg

    return jg.paper_system()
