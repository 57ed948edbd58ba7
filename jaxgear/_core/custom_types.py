"""Type aliases shared across jaxgear (jaxtyping, named axes)."""

from typing import Literal, TypeAlias

from jaxtyping import Array, ArrayLike, Float

Scalar: TypeAlias = Float[Array, ""]
ScalarLike: TypeAlias = float | Float[ArrayLike, ""]
MeshName: TypeAlias = Literal["sun", "ring"]

__all__ = ["Array", "ArrayLike", "Float", "MeshName", "Scalar", "ScalarLike"]
