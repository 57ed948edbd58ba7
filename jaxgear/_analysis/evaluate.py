"""Load-sharing coefficients as a pure function of named parameter values (shared by the analyses)."""

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from .._core.status import STATUS
from .._dynamics.simulate import SolveOptions, solve_plan
from .._system.registry import PARAMETERS, replace_values
from .._system.stiffness import TABLE_PARTS, StiffnessTables, stiffness_tables, table_inputs
from .._system.system import PlanetarySystem
from .coefficients import coefficients, load_sharing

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


def design_tables(
    system: PlanetarySystem, values, params: tuple[str, ...], rigid_ring: bool
) -> StiffnessTables:
    """The stiffness tables (pair tables and ring; the design alone) of `system` with `params` set to `values`
    (`rigid_ring`: which ring table, as in `SolveOptions`)."""
    return stiffness_tables(replace_values(system, params, values), rigid_ring=rigid_ring)


def varying_tables(system: PlanetarySystem, params: tuple[str, ...]) -> tuple[bool, ...]:
    """Which of the stiffness tables (`TABLE_PARTS`: sun pair, ring pair, ring) move with `params`.

    A table moves when a new value of any of the parameters changes what it
    reads of the system (`table_inputs`); `system` must be concrete.
    """
    moved = system
    for p in params:
        value = float(np.asarray(PARAMETERS[p].get(system)))
        moved = PARAMETERS[p].set(moved, 1.5 * value + 1e-3)
    before, after = table_inputs(system), table_inputs(moved)
    return tuple(not _same(before[part], after[part]) for part in TABLE_PARTS)


def _same(a, b) -> bool:
    leaves_a, tree_a = jax.tree_util.tree_flatten(a)
    leaves_b, tree_b = jax.tree_util.tree_flatten(b)
    return tree_a == tree_b and all(
        np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(leaves_a, leaves_b)
    )


def split_tables(tables: StiffnessTables, varying: tuple[bool, ...]) -> tuple[tuple, tuple]:
    """`(shared, moving)`: the tables that do not move with the design and those that do (`varying_tables`), each in `TABLE_PARTS` order with None for the other kind."""
    parts = tuple(getattr(tables, part) for part in TABLE_PARTS)
    shared = tuple(None if vary else t for t, vary in zip(parts, varying, strict=True))
    moving = tuple(t if vary else None for t, vary in zip(parts, varying, strict=True))
    return shared, moving


def join_tables(shared: tuple, moving: tuple) -> StiffnessTables:
    """The `StiffnessTables` of `split_tables`' two parts."""
    return StiffnessTables(*(m if s is None else s for s, m in zip(shared, moving, strict=True)))


def evaluate(
    system: PlanetarySystem,
    values,
    params: tuple[str, ...],
    outputs: tuple[str, ...],
    options: SolveOptions,
    tables: StiffnessTables | None = None,
) -> tuple[jnp.ndarray, STATUS]:
    """`(coefficients (outputs,), status)` of `system` with `params` set to `values` (SI).

    `options`: how `load_sharing` solves (static under jit).
    `tables`: the design's `design_tables`, computed elsewhere (another program); default here.
    """
    s = replace_values(system, params, values)
    if tables is None:
        ls = load_sharing(s, **options.keywords())
    else:
        method, settings = solve_plan(s, options)
        ls = coefficients(method.solve(s, settings, tables))
    return jnp.stack([getattr(ls, o) for o in outputs]), ls.status
