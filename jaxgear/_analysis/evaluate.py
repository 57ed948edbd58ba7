"""Load-sharing coefficients as a pure function of named parameter values (shared by the analyses)."""

from collections.abc import Sequence

import jax.numpy as jnp

from .._core.status import STATUS
from .._system.registry import PARAMETERS, replace_values
from .._system.system import PlanetarySystem
from .coefficients import load_sharing

#: The coefficient names of `LoadSharing` that the analyses can report.
OUTPUTS = (
    "external",
    "internal",
    "mean_based_external",
    "mean_based_internal",
    "peak_based_external",
    "peak_based_internal",
    "dynamic_factor_external",
    "dynamic_factor_internal",
)


def check_names(
    params: str | Sequence[str], outputs: str | Sequence[str]
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The parameter and output names as tuples; ValueError naming any unknown one."""
    params = (params,) if isinstance(params, str) else tuple(params)
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    for p in params:
        if p not in PARAMETERS:
            raise ValueError(f"params: {p!r} is invalid: it must be one of {sorted(PARAMETERS)}.")
    for o in outputs:
        if o not in OUTPUTS:
            raise ValueError(f"outputs: {o!r} is invalid: it must be one of {list(OUTPUTS)}.")
    return params, outputs


def evaluate(
    system: PlanetarySystem, values, params: tuple[str, ...], outputs: tuple[str, ...], kwargs: tuple
) -> tuple[jnp.ndarray, STATUS]:
    """`(coefficients (outputs,), status)` of `system` with `params` set to `values` (SI).

    `kwargs`: the keywords of `load_sharing` as a sorted tuple of pairs (hashable, static under jit).
    """
    ls = load_sharing(replace_values(system, params, values), **dict(kwargs))
    return jnp.stack([getattr(ls, o) for o in outputs]), ls.status
