"""Derivatives of the load-sharing coefficients with respect to named design parameters.

`sensitivity(system, params=[...])` differentiates `load_sharing` through the
solve: forward mode by default (`jax.jvp` for one parameter, `jax.jacfwd` for
several, with `diffrax.ForwardMode`: one tangent per parameter, the cheap way
with a few parameters), reverse mode
on request (`jax.jacrev` through diffrax's checkpointed adjoint). The
max-based coefficients are piecewise smooth (a max over planets and saved
times): the derivative is that of the planet and instant that attain the
maximum, exact while they do not change.
"""

from collections.abc import Sequence
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._core.program import compile_ahead, program
from .._core.status import STATUS
from .._dynamics.methods import AbstractMethod
from .._dynamics.simulate import MethodName, solve_options
from .._system.registry import PARAMETERS, get_parameter, replace_value
from .._system.system import PlanetarySystem
from .coefficients import load_sharing
from .evaluate import check_names, design_tables, evaluate


def _named(params, outputs):
    params, outputs = check_names(params, outputs)
    if not params:
        raise ValueError("params=() is invalid: name at least one parameter.")
    return params, outputs


def coefficient_function(
    system: PlanetarySystem,
    params: Sequence[str],
    outputs: Sequence[str] = ("external", "internal"),
    *,
    adjoint: Literal["reverse", "forward"] = "reverse",
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
):
    """`f(values) -> (coefficients, status)`: the chosen `outputs` of `load_sharing` as a pure function
    of the named parameters' values (shape `(len(params),)`, SI units), for jit / grad / vmap.

    The fundamental period is read from the concrete `system` once, so `f`
    may be traced over any of the parameters.
    """
    options = solve_options(method, periods, rigid_ring, system).with_fundamental(system)
    params, outputs = _named(params, outputs)
    options = options.with_adjoint(adjoint)
    return lambda values: evaluate(system, values, params, outputs, options)


@program(xla_defaults=True)
def _reverse_jacobian(system, values, params, outputs, options):
    # `jacrev`, vmapped over the outputs' cotangents, keeps XLA's defaults (as the several
    # forward tangents below).
    def with_aux(v):
        c, status = evaluate(system, v, params, outputs, options)
        return c, (c, status)

    d, (c, status) = jax.jacrev(with_aux, has_aux=True)(values)
    return c, d, status


def _tables_jvp(system, values, params, rigid_ring, tangent):
    def tables_at(v):
        return design_tables(system, v, params, rigid_ring)

    return eqx.filter_jvp(tables_at, (values,), (tangent,))


def _solve_jvp(system, values, params, outputs, options, tables, tangent, d_tables):
    def coefficients_at(v, tb):
        return evaluate(system, v, params, outputs, options, tb)

    (c, status), (dc, _) = eqx.filter_jvp(coefficients_at, (values, tables), (tangent, d_tables))
    return c, status, dc


@program
def _tables_tangent(system, values, params, rigid_ring):
    """The stiffness tables at `values` and their derivative along the parameters' sum (one tangent)."""
    return _tables_jvp(system, values, params, rigid_ring, jnp.ones_like(values))


@program
def _solve_tangent(system, values, params, outputs, options, tables, d_tables):
    """The coefficients, their derivative along the tables' tangent and the status (one tangent)."""
    c, status, dc = _solve_jvp(
        system, values, params, outputs, options, tables, jnp.ones_like(values), d_tables
    )
    return c, dc[:, None], status


@program
def _tables_tangents(system, values, params, rigid_ring):
    """The stiffness tables at `values` and their derivatives along each parameter (leading axis)."""
    basis = jnp.eye(values.shape[0], dtype=values.dtype)
    return jax.vmap(lambda t: _tables_jvp(system, values, params, rigid_ring, t), out_axes=(None, 0))(basis)


# Several tangents keep XLA's defaults: with jaxgear's options, 5 forward tangents through
# one program ran 1.53 s warm against 1.24 s.
@program(xla_defaults=True)
def _solve_tangents(system, values, params, outputs, options, tables, d_tables):
    """The coefficients, their derivatives (outputs, params) and the status, the tables' derivatives carried in."""
    basis = jnp.eye(values.shape[0], dtype=values.dtype)

    def one(t, dt):
        return _solve_jvp(system, values, params, outputs, options, tables, t, dt)

    c, status, dc = jax.vmap(one, out_axes=(None, None, 0))(basis, d_tables)
    return c, dc.T, status


def _forward_jacobian(system, values, params, outputs, options):
    # The tangents as two programs: the stiffness tables' (the pair tables and the ring,
    # which depend on the design alone) and the solve's, the tables' tangents carried in. On
    # a first call the two compile side by side (`compile_ahead`). One tangent is `jax.jvp`,
    # not a vmap of it over a batch of one (which compiled the solve's tangent batched: 27 s
    # cold against 17 s, 0.55 s warm against 0.33 s; paper stage, 2 cores); several are
    # `jax.jacfwd`'s vmap of it over the parameters.
    rigid_ring = options.rigid_ring
    one = values.shape[0] == 1
    tables_program = _tables_tangent if one else _tables_tangents
    solve_program = _solve_tangent if one else _solve_tangents

    def run():
        tables, d_tables = tables_program(system, values, params, rigid_ring)
        return solve_program(system, values, params, outputs, options, tables, d_tables)

    return compile_ahead(run, (system, values, params, outputs, options))


class Sensitivity(eqx.Module):
    """Derivatives of load-sharing coefficients at one design.

    **Fields:** `params`, `units`, `outputs` (names, static); `values`
    (params,), the design point (SI); `coefficients` (outputs,);
    `derivative` (outputs, params), $\\partial\\Omega/\\partial p$ in
    1/unit of each parameter; `elasticity` (outputs, params),
    $(p/\\Omega)\\,\\partial\\Omega/\\partial p$ (dimensionless: % change of the
    coefficient per % change of the parameter); `status`, a `jaxgear.STATUS`.
    """

    params: tuple[str, ...] = eqx.field(static=True)
    units: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)
    values: Float[Array, " params"]
    coefficients: Float[Array, " outputs"]
    derivative: Float[Array, "outputs params"]
    elasticity: Float[Array, "outputs params"]
    status: STATUS

    def d(self, output: str, param: str) -> float:
        """$\\partial$ `output` / $\\partial$ `param` (1/unit of `param`)."""
        return float(self.derivative[self.outputs.index(output), self.params.index(param)])

    def format(self) -> str:
        lines = [
            f"{'parameter':<26}{'value':>12} {'unit':<6}"
            + "".join(f"{'d ' + o:>24}{'elasticity':>12}" for o in self.outputs)
        ]
        for j, p in enumerate(self.params):
            row = f"{p:<26}{float(self.values[j]):12.5g} {self.units[j]:<6}"
            for i in range(len(self.outputs)):
                row += f"{float(self.derivative[i, j]):24.6g}{float(self.elasticity[i, j]):12.4g}"
            lines.append(row)
        coef = ", ".join(f"{o} = {float(c):.6f}" for o, c in zip(self.outputs, self.coefficients))
        lines.append(f"at {coef}; status: {STATUS[self.status]}")
        return "\n".join(lines)


def sensitivity(
    system: PlanetarySystem,
    params: str | Sequence[str] = ("sleeve_thickness",),
    *,
    outputs: str | Sequence[str] = ("external", "internal"),
    mode: Literal["forward", "reverse"] = "forward",
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> Sensitivity:
    """d(coefficient)/d(parameter) for named parameters, in physical units and as elasticities.

    **Arguments:**

    - `system`: a concrete `PlanetarySystem`.
    - `params`: names from `jaxgear.PARAMETERS` (e.g. `"sleeve_thickness"`,
      `"pin_tangential"`, `"mesh_damping_ratio"`, `"input_speed"`).
    - `outputs`: coefficient names of `LoadSharing` (default the max-based
      `"external"` and `"internal"`).
    - `mode`: `"forward"` (`jax.jvp` for one parameter, `jax.jacfwd` for several, `diffrax.ForwardMode`; default) or
      `"reverse"` (`jax.jacrev`).
    - other keywords go to `load_sharing` (e.g. `method=`, default the periodic orbit).

    **Returns:** a `Sensitivity`.
    """
    options = solve_options(method, periods, rigid_ring, system).with_fundamental(system)
    params, outputs = _named(params, outputs)
    if mode not in ("forward", "reverse"):
        raise ValueError(f"mode={mode!r} is invalid: it must be 'forward' or 'reverse'.")
    values = jnp.stack([jnp.asarray(get_parameter(system, p), dtype=jnp.result_type(float)) for p in params])
    jacobian = _forward_jacobian if mode == "forward" else _reverse_jacobian
    coef, deriv, status = jacobian(system, values, params, outputs, options.with_adjoint(mode))
    elasticity = deriv * values[None, :] / coef[:, None]
    units = tuple(PARAMETERS[p].unit for p in params)
    return Sensitivity(params, units, outputs, values, coef, deriv, elasticity, status)


def finite_difference(
    system: PlanetarySystem,
    param: str,
    output: str = "internal",
    *,
    rel_step: float = 1e-4,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
) -> float:
    """Central finite difference of one coefficient (for checking gradients; eager).

    **Arguments:**

    - `system`.
    - `param`, a name of `PARAMETERS`.
    - `output`, a `LoadSharing` coefficient.
    - `rel_step`, the step relative to the value (or absolute where it is 0).
    - other keywords go to `load_sharing`.

    **Returns:** the derivative, 1/unit of `param`.
    """
    options = solve_options(method, periods, rigid_ring, system).with_fundamental(system)
    _named((param,), (output,))
    p0 = float(get_parameter(system, param))
    h = rel_step * (abs(p0) if p0 != 0 else 1.0)

    def at(value):  # the eager load_sharing: one compiled solve for every parameter and output
        result = load_sharing(replace_value(system, param, value), **options.keywords())
        return float(getattr(result, output))

    return float(np.float64(at(p0 + h) - at(p0 - h)) / (2 * h))
