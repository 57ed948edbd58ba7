"""One declaration per physical parameter: quantity (so its SI unit), rule, default and doc.

Every continuous field of a parameter set is declared once, in the metadata
of its `eqx.field` on its `eqx.Module`:

```python
sleeve_thickness: Array = eqx.field(
    converter=as_float, metadata=declare("length", POSITIVE, "sleeve wall thickness t")
)
```

The declaration is kept in the field's metadata (`Spec`). From it come the
construction checks and their messages (`check_fields`), the same rule under
`jax.jit` / `jax.vmap` (`traced_check`, an `eqx.error_if`), the parameter
registry `jaxgear.PARAMETERS`, the design-file keys and their units, the CLI's
`--set` / `--vary` parsing and the parameter table of `docs/design_files.md`.
"""

import dataclasses
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .checks import check_once, concrete_values, fmt

#: SI unit of each quantity a parameter may have.
SI_UNITS: dict[str, str] = {
    "length": "m",
    "small_length": "m",
    "angle": "rad",
    "one": "-",
    "mass": "kg",
    "inertia": "kg m^2",
    "stiffness": "N/m",
    "modulus": "Pa",
    "density": "kg/m^3",
    "speed": "rad/s",
    "torque": "N m",
}


class Rule(NamedTuple):
    """What a value of a parameter must satisfy.

    **Fields:** `text`, the rule as a message reads it (`"it must be > 0"`);
    `test`, elementwise on a numpy or JAX array, true where the value passes
    (written with operators only, so it runs on both); `bounds`, the open or
    closed interval it allows, `(lower, upper)`, `None` for no bound.
    """

    text: str
    test: Callable[[Any], Any]
    bounds: tuple[float | None, float | None] = (None, None)

    @property
    def short(self) -> str:
        """The rule as a table shows it: `> 0`, `finite`, `in (-1, 0.5)`."""
        return self.text.removeprefix("it must be ").removeprefix("it must lie ")

    def holds(self, value) -> bool:
        """True when every element of the concrete `value` is finite and passes."""
        arr = np.asarray(value, dtype=float)
        return bool(np.all(np.isfinite(arr)) and np.all(self.test(arr)))


POSITIVE = Rule("it must be > 0", lambda a: a > 0, (0.0, None))
NONNEGATIVE = Rule("it must be >= 0", lambda a: a >= 0, (0.0, None))
FINITE = Rule("it must be finite", lambda a: a == a)


def between(lower: float, upper: float, text: str) -> Rule:
    """The open interval $(lower, upper)$; `text` is the rule as the message states it."""
    return Rule(text, lambda a: (a > lower) & (a < upper), (lower, upper))


def below_abs(limit: float, text: str) -> Rule:
    """$|x| < limit$."""
    return Rule(text, lambda a: (a < limit) & (a > -limit), (-limit, limit))


class Spec(NamedTuple):
    """The declaration of one parameter field (see the module docstring).

    **Fields:** `quantity`, a key of `SI_UNITS`; `rule`; `doc`, one line;
    `shape`, what the field may hold: `"scalar"`, `"planets"` (one value for
    all planets or one per planet, `(n_planets,)`), `"pins"` (one per
    planet, exactly `(n_planets,)`) or `"table"` (one value, `(n_planets,)`
    or `(n_planets, harmonics)`); `label`, the name construction messages
    use when it is not the field's own.
    """

    quantity: str
    rule: Rule
    doc: str
    shape: str = "scalar"
    label: str | None = None

    @property
    def per_planet(self) -> bool:
        """The field may differ from planet to planet."""
        return self.shape != "scalar"

    @property
    def unit(self) -> str:
        """The SI unit of the value."""
        return SI_UNITS[self.quantity]


_SPEC = "jaxgear_spec"
#: What a parameter field may hold (see `Spec`).
SHAPES = ("scalar", "planets", "pins", "table")


def declare(quantity: str, rule: Rule, doc: str, *, shape: str = "scalar", label: str | None = None) -> dict:
    """A float field's declaration, as the metadata of its `eqx.field`:

    ```python
    t: Array = eqx.field(converter=as_float, metadata=declare("length", POSITIVE, "sleeve wall thickness"))
    ```
    """
    if quantity not in SI_UNITS:
        raise ValueError(f"quantity={quantity!r} is invalid: it must be one of {sorted(SI_UNITS)}.")
    if shape not in SHAPES:
        raise ValueError(f"shape={shape!r} is invalid: it must be one of {SHAPES}.")
    return {_SPEC: Spec(quantity, rule, doc, shape, label)}


def field_specs(cls_or_module) -> dict[str, Spec]:
    """The declared parameter fields of a Module class (or instance), in field order."""
    return {
        f.name: f.metadata[_SPEC]
        for f in dataclasses.fields(cls_or_module)
        if _SPEC in f.metadata  # the declared float leaves only
    }


def field_default(cls, name: str) -> Any:
    """The declared default of field `name` of `cls`, or `dataclasses.MISSING`."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f.default
    raise ValueError(f"{cls.__name__} has no field {name!r}.")


def rule_message(name: str, value, rule: Rule) -> str:
    """The one message every check gives: `name=value is invalid: rule.`"""
    return f"{name}={fmt(np.asarray(value, dtype=float))} is invalid: {rule.text}."


def check_value(name: str, value, rule: Rule) -> None:
    """`ValueError` with `rule_message` if the concrete `value` breaks `rule` (skipped when traced)."""
    arr = concrete_values(value)
    if arr is None:
        return
    arr = np.asarray(arr, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}={fmt(arr)} is invalid: it must be finite.")
    if not np.all(rule.test(arr)):
        raise ValueError(rule_message(name, arr, rule))


def check_fields(module: eqx.Module) -> None:
    """Every declared field of `module` against its rule (the construction checks' first part;
    once for a set of host values, `check_once`)."""

    def check():
        for name, spec in field_specs(module).items():
            check_value(spec.label or name, getattr(module, name), spec.rule)

    check_once(module, check, "fields")


def traced_check(name: str, value, rule: Rule):
    """`value`, with `eqx.error_if` raising the rule's message when it breaks `rule` under tracing.

    The returned value must be the one used (so the check stays in the program).
    """
    value = jnp.asarray(value)
    bad = ~jnp.all(jnp.isfinite(value) & rule.test(value))
    return eqx.error_if(value, bad, f"{name} is invalid: {rule.text} (a traced value broke it).")


def is_close_to(value: float, bound: float) -> bool:
    """True when `value` equals `bound` up to a few float64 roundings (a bound met exactly)."""
    return math.isclose(value, bound, rel_tol=8 * np.finfo(float).eps, abs_tol=0.0)
