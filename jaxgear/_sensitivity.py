"""Derivatives of the load-sharing coefficients with respect to named design parameters.

`sensitivity(system, params=[...])` differentiates `load_sharing` through the
solve: forward mode by default (`jax.jacfwd` with `diffrax.ForwardMode`: one
tangent per parameter, the cheap way with a few parameters), reverse mode
on request (`jax.jacrev` through diffrax's checkpointed adjoint). The
max-based coefficients are piecewise smooth (a max over planets and saved
times): the derivative is that of the planet and instant that attain the
maximum, exact while they do not change.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._custom_types import Array
from ._metrics import load_sharing
from ._params import PARAMETERS, get_parameter, set_parameters
from ._solve import fundamental_period

OUTPUTS = ("external", "internal", "mean_based_external", "mean_based_internal", "peak_based_external",
           "peak_based_internal", "dynamic_factor_external", "dynamic_factor_internal")


def _check_names(params, outputs):
    params = (params,) if isinstance(params, str) else tuple(params)
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    for p in params:
        if p not in PARAMETERS:
            raise ValueError(f"params: {p!r} is invalid: it must be one of {sorted(PARAMETERS)}.")
    for o in outputs:
        if o not in OUTPUTS:
            raise ValueError(f"outputs: {o!r} is invalid: it must be one of {list(OUTPUTS)}.")
    if not params:
        raise ValueError("params=() is invalid: name at least one parameter.")
    return params, outputs


def _coefficients(system, values, params, outputs, kwargs):
    ls = load_sharing(set_parameters(system, params, values), **dict(kwargs))
    return jnp.stack([getattr(ls, o) for o in outputs]), ls.status


_coefficients_jit = eqx.filter_jit(_coefficients)


def coefficient_function(system, params, outputs=("external", "internal"), *, adjoint="reverse",
                         **load_sharing_kwargs):
    """`f(values) -> (coefficients, status)`: the chosen `outputs` of `load_sharing` as a pure function
    of the named parameters' values (shape `(len(params),)`, SI units), for jit / grad / vmap.

    The fundamental period is read from the concrete `system` once, so `f`
    may be traced over any of the parameters.
    """
    params, outputs = _check_names(params, outputs)
    load_sharing_kwargs.setdefault("fundamental", fundamental_period(system))
    kwargs = tuple(sorted(dict(load_sharing_kwargs, adjoint=adjoint).items()))
    return lambda values: _coefficients(system, values, params, outputs, kwargs)


@eqx.filter_jit
def _jacobian(system, values, params, outputs, kwargs, mode):
    def with_aux(v):
        c, status = _coefficients(system, v, params, outputs, kwargs)
        return c, (c, status)

    jac = jax.jacfwd if mode == "forward" else jax.jacrev
    d, (c, status) = jac(with_aux, has_aux=True)(values)
    return c, d, status


class Sensitivity(eqx.Module):
    """Derivatives of load-sharing coefficients at one design.

    **Fields:** `params`, `units`, `outputs` (names, static); `values`
    (params,), the design point (SI); `coefficients` (outputs,);
    `derivative` (outputs, params), $\\partial\\Omega/\\partial p$ in
    1/unit of each parameter; `elasticity` (outputs, params),
    $(p/\\Omega)\\,\\partial\\Omega/\\partial p$ (dimensionless: % change of the
    coefficient per % change of the parameter); `status` (0 ok).
    """

    params: tuple[str, ...] = eqx.field(static=True)
    units: tuple[str, ...] = eqx.field(static=True)
    outputs: tuple[str, ...] = eqx.field(static=True)
    values: Array
    coefficients: Array
    derivative: Array
    elasticity: Array
    status: Array

    def d(self, output: str, param: str) -> float:
        """$\\partial$ `output` / $\\partial$ `param` (1/unit of `param`)."""
        return float(self.derivative[self.outputs.index(output), self.params.index(param)])

    def format(self) -> str:
        lines = [f"{'parameter':<26}{'value':>12} {'unit':<6}"
                 + "".join(f"{'d ' + o:>24}{'elasticity':>12}" for o in self.outputs)]
        for j, p in enumerate(self.params):
            row = f"{p:<26}{float(self.values[j]):12.5g} {self.units[j]:<6}"
            for i in range(len(self.outputs)):
                row += f"{float(self.derivative[i, j]):24.6g}{float(self.elasticity[i, j]):12.4g}"
            lines.append(row)
        coef = ", ".join(f"{o} = {float(c):.6f}" for o, c in zip(self.outputs, self.coefficients))
        lines.append(f"at {coef}; status {int(self.status)}")
        return "\n".join(lines)


def sensitivity(system, params=("sleeve_thickness",), *, outputs=("external", "internal"), mode: str = "forward",
                method: str = "periodic", **load_sharing_kwargs) -> Sensitivity:
    """d(coefficient)/d(parameter) for named parameters, in physical units and as elasticities.

    **Arguments:**

    - `system`: a concrete `PlanetarySystem`.
    - `params`: names from `jaxgear.PARAMETERS` (e.g. `"sleeve_thickness"`,
      `"pin_tangential_error"`, `"mesh_damping_ratio"`, `"input_speed"`).
    - `outputs`: coefficient names of `LoadSharing` (default the max-based
      `"external"` and `"internal"`).
    - `mode`: `"forward"` (`jax.jacfwd`, `diffrax.ForwardMode`; default) or
      `"reverse"` (`jax.jacrev`).
    - `method`: `"periodic"` (default: the periodic orbit, no transient) or
      `"transient"`; other keywords go to `load_sharing`.
    """
    params, outputs = _check_names(params, outputs)
    if mode not in ("forward", "reverse"):
        raise ValueError(f"mode={mode!r} is invalid: it must be 'forward' or 'reverse'.")
    values = jnp.stack([jnp.asarray(get_parameter(system, p), dtype=jnp.result_type(float)) for p in params])
    load_sharing_kwargs.setdefault("fundamental", fundamental_period(system))
    kwargs = tuple(sorted(dict(load_sharing_kwargs, adjoint=mode, method=method).items()))
    coef, deriv, status = _jacobian(system, values, params, outputs, kwargs, mode)
    elasticity = deriv * values[None, :] / coef[:, None]
    units = tuple(PARAMETERS[p][2] for p in params)
    return Sensitivity(params, units, outputs, values, coef, deriv, elasticity, status)


def finite_difference(system, param: str, output: str = "internal", *, rel_step: float = 1e-4,
                      method: str = "periodic", **load_sharing_kwargs) -> float:
    """Central finite difference of one coefficient (for checking gradients; eager)."""
    load_sharing_kwargs.setdefault("fundamental", fundamental_period(system))
    kwargs = tuple(sorted(dict(load_sharing_kwargs, method=method).items()))
    f = _coefficients_jit
    p0 = float(get_parameter(system, param))
    h = rel_step * (abs(p0) if p0 != 0 else 1.0)
    hi = float(f(system, jnp.array([p0 + h]), (param,), (output,), kwargs)[0][0])
    lo = float(f(system, jnp.array([p0 - h]), (param,), (output,), kwargs)[0][0])
    return float(np.float64(hi - lo) / (2 * h))
