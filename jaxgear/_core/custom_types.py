"""Type aliases shared across jaxgear (jaxtyping, named axes).

A parameter set's numbers are numpy arrays until a JAX transformation or
program takes them (`jaxgear._core.checks.as_float`), so an `Array` here is
a JAX or a numpy array, and a `Scalar` either, or a numpy scalar.
"""

from typing import TYPE_CHECKING, Literal, TypeAlias

import numpy as np
from jaxtyping import Array as JaxArray
from jaxtyping import ArrayLike, Float

if TYPE_CHECKING:
    Array: TypeAlias = JaxArray | np.ndarray
else:  # at run time numpy's 0-d arithmetic gives numpy scalars too
    Array: TypeAlias = JaxArray | np.ndarray | np.floating
Scalar: TypeAlias = Float[JaxArray | np.ndarray | np.floating, ""]
ScalarLike: TypeAlias = float | Float[ArrayLike, ""]
MeshName: TypeAlias = Literal["sun", "ring"]

__all__ = ["Array", "ArrayLike", "Float", "MeshName", "Scalar", "ScalarLike"]
