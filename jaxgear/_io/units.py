"""Units of design-file keys: a unit suffix per quantity, read and written as exact decimals.

A unit that is a power of ten (mm, µm, GPa, kN·m) is a shift of the decimal point, so the
shortest decimal of the SI value, shifted, reads back to the same float. Degrees and rpm are
not powers of ten: a value is written in them only when it reads back exactly.
"""

import decimal
import math
from typing import Any

# Units of each quantity: unit suffix -> ("shift", k): SI = value * 10**k, exact in decimal;
# or ("factor", f): SI = float(value) * f. The first unit is the one written.
UNITS: dict[str, dict[str, tuple[str, Any]]] = {
    "length": {"mm": ("shift", -3), "m": ("shift", 0), "um": ("shift", -6)},
    "small_length": {"um": ("shift", -6), "mm": ("shift", -3), "m": ("shift", 0)},
    "angle": {"deg": ("factor", math.pi / 180.0), "rad": ("shift", 0)},
    "speed": {"rpm": ("factor", math.pi / 30.0), "rad_per_s": ("shift", 0)},
    "torque": {"Nm": ("shift", 0), "kNm": ("shift", 3)},
    "stiffness": {"N_per_m": ("shift", 0), "N_per_um": ("shift", 6)},
    "modulus": {"GPa": ("shift", 9), "MPa": ("shift", 6), "Pa": ("shift", 0)},
    "density": {"kg_per_m3": ("shift", 0)},
    "mass": {"kg": ("shift", 0)},
    "inertia": {"kg_m2": ("shift", 0)},
}

_DEC = decimal.Context(prec=60)


# --------------------------------------------------------------------------- numbers and units


def to_si(value: decimal.Decimal, unit: tuple[str, Any]) -> float:
    kind, k = unit
    if kind == "shift":
        return float(value.scaleb(k, _DEC))
    return float(value) * k


def exact_decimal(x: float, conv: tuple[str, Any]) -> decimal.Decimal | None:
    """The shortest decimal that reads back to `x` in this unit, or None if none does."""
    kind, k = conv
    if kind == "shift":
        # A power-of-ten unit shifts the decimal point of the shortest repr: always exact.
        return _tidy(decimal.Decimal(repr(x)).scaleb(-k, _DEC))
    if not math.isfinite(x):
        return None
    y = x / k
    for digits in range(1, 18):
        d = decimal.Decimal(f"{y:.{digits}g}")
        if to_si(d, conv) == x:
            return _tidy(d)
    return None


def _tidy(d: decimal.Decimal) -> decimal.Decimal:
    """The same number, written plainly (`20`, `0.0035`) or, when very large or small, as `4.5e7`."""
    if not d.is_finite():
        return d
    d = d.normalize(_DEC)
    if d.is_zero():
        return decimal.Decimal("-0") if d.is_signed() else decimal.Decimal("0")
    if -5 <= d.adjusted() < 7:
        return decimal.Decimal(format(d, "f"))
    return d


def decimal_tree(value, units, fail):
    """A nested list of TOML numbers -> nested list of floats (SI), checked for being numbers."""
    if isinstance(value, list):
        return [decimal_tree(v, units, fail) for v in value]
    if isinstance(value, bool) or not isinstance(value, (int, decimal.Decimal)):
        fail(f"it must be a number, got {type(value).__name__}")
    return to_si(decimal.Decimal(value), units)
