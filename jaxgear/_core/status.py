"""What happened in a solve: `STATUS`, one enumeration for every result object.

After diffrax's `RESULTS`: an `eqx.Enumeration` with a message per value, so
a result says what went wrong in words (`STATUS[result.status]`) and works
inside `jit` and `vmap` (`STATUS.where`). The values keep the integer codes
jaxgear used before (0 ok, 1 solver failure, 2 non-finite, 3 unstable,
4 invalid input, 5 never loaded), and add 6 for a periodic orbit that does
not close.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np


class STATUS(eqx.Enumeration):
    """Outcome of a jaxgear solve or of one design in a batch."""

    successful = "ok"
    solver_failed = "the ODE solver failed before the end of its step grid"
    nonfinite = (
        "non-finite state (the solve overflowed: its steps pass their stability limit, as on a stage "
        "slower than its default count of at most 4096 steps per mesh period covers, or with a "
        "steps_per_period given too small: give more, e.g. jg.Periodic(steps_per_period=8192))"
    )
    unstable = "parametrically unstable: a Floquet multiplier has modulus >= 1"
    invalid_input = "invalid input (see the row's message)"
    never_loaded = "a mesh is never loaded (its teeth are apart at every saved instant)"
    not_closed = "the periodic orbit does not close (segments that do not join, or Newton shooting that did not converge)"


class DESIGN_STATUS(eqx.Enumeration):
    """Outcome of a design optimisation (`jaxgear.optimise`, `jaxgear.pareto`), as `STATUS` is of a solve.

    `design.status == DESIGN_STATUS.converged`; `DESIGN_STATUS[design.status]` is its message
    and `status_name(design.status)` its name (`"converged"`, as the command line's JSON
    writes it).
    """

    converged = "converged: the KKT residual met the tolerance"
    infeasible = "infeasible: a constraint is still violated (the least-violating design is returned)"
    max_iterations = "not converged: the evaluation budget is spent"
    stalled = "not converged: the line search failed in three outer iterations"
    solve_failed = "the first design's solve failed"


# The only place that reads or writes an item's integer codes (equinox keeps them in `_value`).


def status_codes(status: STATUS) -> np.ndarray:
    """The integer codes of a `STATUS` item (any shape), as a numpy array."""
    return np.asarray(status._value)


def status_code_array(status: STATUS):
    """The integer codes of a (possibly traced) `STATUS` item, as a jax array."""
    return jnp.asarray(status._value)


def status_from_codes(codes) -> STATUS:
    """A `STATUS` item holding the integer `codes` (any shape; numpy or jax)."""
    return eqx.tree_at(lambda s: s._value, STATUS.successful, jnp.asarray(codes, dtype=jnp.int32))


def status_name(item) -> str:
    """The name of an item of `STATUS` or `DESIGN_STATUS` (unbatched), e.g. `"converged"`."""
    code = int(np.asarray(item._value))
    for name, other in item._enumeration._name_to_item.items():
        if int(np.asarray(other._value)) == code:
            return name
    raise ValueError(f"{item!r} is not an item of {item._enumeration.__name__}.")
