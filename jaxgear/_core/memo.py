"""Results kept for the design that gave them: a repeated call on the same numbers is a look-up.

`memoised(fun)` wraps a pure function of pytrees: when every array leaf of
its arguments is a concrete number (no tracer), the result is kept under the
arguments' exact values (tree structure, static fields, shapes, dtypes and
bytes), and a later call with the same values returns it without running
`fun`. Under a trace, and while `compile_ahead` lowers its programs (their
values are stand-in zeros then), the function just runs. The store keeps the most
recently used `size` results per function (least recently used dropped).
"""

import collections
import functools
import threading
from collections.abc import Callable
from typing import Any

import jax
import numpy as np
from jax.core import Tracer

from .program import lowering_ahead

_LOCK = threading.Lock()


def _key(args) -> tuple | None:
    leaves, treedef = jax.tree_util.tree_flatten(args)
    parts: list[Any] = [treedef]
    for leaf in leaves:
        if isinstance(leaf, Tracer):
            return None
        if isinstance(leaf, (np.ndarray, np.generic, jax.Array)):
            a = np.asarray(leaf)
            parts.append((a.shape, a.dtype.str, a.tobytes()))
        else:
            try:
                hash(leaf)
            except TypeError:
                return None
            parts.append(leaf)
    return tuple(parts)


def memoised(fun: Callable | None = None, *, size: int = 32, on: Callable | None = None) -> Any:
    """Decorator: keep `fun`'s results for its last `size` distinct concrete arguments.

    `on(*args)`, if given, picks what of the arguments the result depends on (the key);
    default all of them.
    """
    if fun is None:
        return functools.partial(memoised, size=size, on=on)
    store: collections.OrderedDict = collections.OrderedDict()

    @functools.wraps(fun)
    def wrapper(*args):
        key = None if lowering_ahead() else _key(args if on is None else on(*args))
        if key is None:
            return fun(*args)
        with _LOCK:
            if key in store:
                store.move_to_end(key)
                return store[key]
        value = fun(*args)
        with _LOCK:
            store[key] = value
            while len(store) > size:
                store.popitem(last=False)
        return value

    wrapper.cache_clear = store.clear  # pyright: ignore[reportAttributeAccessIssue]
    return wrapper
