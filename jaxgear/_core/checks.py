"""Construction-time validation helpers.

Three tiers of error handling (STYLE.md): impossible static facts raise
`ValueError` here, naming the parameter, its value and the rule. Values that
are traced (inside `jax.grad`, `jax.vmap`, `jax.jit`) cannot be inspected at
construction; those checks are skipped here and repeated with `eqx.error_if`
at the entry points that consume them.
"""

import jax.core
import jax.numpy as jnp
import numpy as np


def is_concrete(value) -> bool:
    """True when `value` holds numbers we can look at now (no tracer inside)."""
    return not isinstance(value, jax.core.Tracer)


def concrete_values(value):
    """Return a numpy view of `value`, or None if it is traced."""
    if not is_concrete(value):
        return None
    return np.asarray(value)


def concrete_all(*values) -> list[np.ndarray] | None:
    """numpy views of all `values`, or None if any of them is traced."""
    out = [concrete_values(v) for v in values]
    if any(v is None for v in out):
        return None
    return [v for v in out if v is not None]


def require(name: str, value, ok, rule: str) -> None:
    """Raise `ValueError` if the concrete `value` of parameter `name` breaks `rule`.

    `ok` is a function from a numpy array to a boolean array; every element
    must pass. Non-finite values always fail.
    """
    arr = concrete_values(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}={fmt(arr)} is invalid: it must be finite.")
    if not np.all(ok(arr)):
        raise ValueError(f"{name}={fmt(arr)} is invalid: {rule}.")


def require_positive(name: str, value) -> None:
    require(name, value, lambda a: a > 0, "it must be > 0")


def require_nonnegative(name: str, value) -> None:
    require(name, value, lambda a: a >= 0, "it must be >= 0")


def require_finite(name: str, value) -> None:
    require(name, value, lambda a: np.ones_like(a, dtype=bool), "it must be finite")


def require_int(name: str, value, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(
            f"{name}={value!r} is invalid: it must be a Python int (it sets array shapes, so it is static)."
        )
    if value < minimum:
        raise ValueError(f"{name}={value} is invalid: it must be >= {minimum}.")


def fmt(arr: np.ndarray) -> str:
    """A value as messages show it: 6 significant digits, arrays abridged."""
    if arr.ndim == 0:
        return f"{float(arr):.6g}"
    return np.array2string(arr, precision=6, threshold=8)


def namespace(*values):
    """`numpy` when no value is a JAX array (nor traced), else `jax.numpy`.

    Parameter sets hold numbers as numpy arrays (`as_float`): their derived
    quantities and construction checks are host arithmetic, with no JAX
    operation dispatched; under a trace, or given JAX arrays, the same code is JAX's.
    """
    return jnp if any(isinstance(v, jax.Array) for v in values) else np


def as_float(x):
    """Converter for float leaves: keep tracers and JAX arrays, turn numbers into numpy float arrays.

    Numbers stay on the host (numpy, in JAX's default float precision): a parameter set is
    built and checked without dispatching a JAX operation per field, and every JAX
    transformation and compiled program takes numpy leaves as it takes its own arrays.
    """
    if isinstance(x, jax.Array):
        return x if jnp.issubdtype(x.dtype, jnp.floating) else x.astype(default_float())
    return np.asarray(x, dtype=default_float())


def default_float() -> type:
    """JAX's default float type now: float64 with `jax_enable_x64`, else float32."""
    return np.float64 if jax.config.read("jax_enable_x64") else np.float32


# Host values of parameter sets whose construction checks passed: the same numbers again (a
# design rebuilt with one field changed keeps its gears, say) are not checked twice.
_PASSED: dict[tuple, None] = {}
_PASSED_MOST = 4096


def _host_key(obj) -> tuple | None:
    """`obj`'s class, static fields and every leaf's exact value; None where a leaf is a JAX array
    (a tracer, or a value on a device): host numbers only, as `as_float` keeps them."""
    leaves, treedef = jax.tree_util.tree_flatten(obj)
    values = []
    for leaf in leaves:
        if isinstance(leaf, jax.Array):  # a tracer, or a device array (no transfer to key it)
            return None
        if isinstance(leaf, (np.ndarray, np.generic)):
            values.append((leaf.dtype.str, leaf.shape, leaf.tobytes()))
        else:
            values.append(leaf)
    return (type(obj), treedef, tuple(values))


def check_once(obj, check, tag: str = "") -> None:
    """Run `check()` (which raises on a bad value) unless `obj`'s exact host values passed it
    (the check named `tag`) before.

    Construction checks run on host numbers and raise `ValueError`; a parameter set rebuilt from
    the same numbers (every `replace` rebuilds the whole tree) passes them again, so the key of
    those numbers is kept and the checks are skipped for it. Traced values are always checked.
    """
    try:
        key = _host_key(obj)
        key = None if key is None else (tag, *key)
        seen = key is not None and key in _PASSED
    except TypeError:  # a static field that cannot be hashed: check every time
        key, seen = None, False
    if seen:
        return
    check()
    if key is not None:
        if len(_PASSED) >= _PASSED_MOST:
            _PASSED.clear()
        _PASSED[key] = None
