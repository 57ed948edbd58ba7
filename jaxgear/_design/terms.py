"""Design terms: named scalar quantities of a design, for objectives and constraints.

Each term is a pure function of a `PlanetarySystem` (and, for the dynamic
ones, of its `LoadSharing`), jittable and differentiable in every float of
the system. `value` is the quantity reported; `smooth` is what a gradient
method sees (the same for every term except the max-based coefficients,
whose maximum over time and planets is replaced by a log-sum-exp at a stated
temperature, a lower bound within $T\\log n$ of it). A `Limit` makes a term a
constraint $g \\le 0$ in relative form: $v/u - 1$ for an upper limit $u$,
$1 - v/l$ for a lower limit $l$.

Terms: `Coefficient` (a load-sharing coefficient, Zhao et al. 2019 eq. (24)),
`RobustCoefficient` (its quantile over a tolerance distribution,
`jaxgear.robust_coefficient`), `SleeveMass`, `SleeveStress`, `RimStress`
(peak von Mises stress of the solid ring model under the nominal mesh force,
`jaxgear.ring_stress`), `RingDeflection` (`jaxgear.ring_deflection`),
`RingMeshStiffness` (`jaxgear.ring_mesh_stiffness`), `ContactMargin` (the
smallest mesh force over the window per nominal mesh force: below 0 the
teeth of the linear contact model are in tension, i.e. contact is lost) and
`FrequencyMargin` (the smallest relative distance of a natural frequency,
Lin & Parker 1999, from a mesh-frequency harmonic at the operating speed).
"""

import math
from typing import ClassVar, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp

from .._analysis.coefficients import LoadSharing, smooth_max
from .._analysis.evaluate import OUTPUTS
from .._analysis.ring_response import ring_deflection, ring_mesh_stiffness, ring_stress
from .._dynamics.matrices import stage_matrices
from .._dynamics.simulate import SolveOptions
from .._ring.stress import RingStress
from .._studies.tolerance import Tolerance, robust_coefficient
from .._system.kinematics import carrier_speed, nominal_mesh_force
from .._system.lumped_stage import lumped_stage
from .._system.system import PlanetarySystem


class Context(NamedTuple):
    """What a term may read besides the system: the design's `LoadSharing` (None unless a term is dynamic), how it is solved (`SolveOptions`) and the design's `RingStress` (None unless computed once for several stress terms)."""

    load_sharing: LoadSharing | None
    options: SolveOptions | None
    ring_stress: RingStress | None = None


def shared_context(
    system: PlanetarySystem, terms, load_sharing: LoadSharing | None, options: SolveOptions | None
) -> Context:
    """The `Context` of one evaluation of `terms`: the solid ring's stresses solved once when two or more terms read them (a sleeve- and a rim-stress limit: one solve, not two)."""
    readers = sum(1 for t in terms if t.reads_ring_stress)
    return Context(load_sharing, options, ring_stress(system) if readers > 1 else None)


def _ring_stress(system, ctx):
    return ring_stress(system) if ctx.ring_stress is None else ctx.ring_stress


class Term(eqx.Module):
    """A named scalar quantity of a design (abstract).

    `value(system, ctx)` (SI units, `unit`); `smooth(system, ctx)`, its
    differentiable stand-in (default the value); `dynamic` says whether it
    needs the design's `LoadSharing` (`ctx.load_sharing`, else None);
    `ctx.options` how the design's load sharing is solved (`SolveOptions`); `positive` says that the
    quantity is > 0 for every design (a limit on it must be too); `reads_ring_stress` says
    whether it reads `jaxgear.ring_stress` (then `ctx.ring_stress`, when the
    evaluation solved it once for several such terms).
    """

    dynamic: ClassVar[bool] = False
    reads_ring_stress: ClassVar[bool] = False
    positive: ClassVar[bool] = False

    @property
    def name(self) -> str:
        raise NotImplementedError

    @property
    def unit(self) -> str:
        raise NotImplementedError

    def value(self, system: PlanetarySystem, ctx: "Context"):
        raise NotImplementedError

    def smooth(self, system: PlanetarySystem, ctx: "Context"):
        return self.value(system, ctx)

    def value_and_smooth(self, system: PlanetarySystem, ctx: "Context"):
        """`(value, smooth)` from one evaluation (what the solver traces: a term's solve once, not twice)."""
        v = self.value(system, ctx)
        return v, v


class Coefficient(Term):
    """A load-sharing coefficient of the design (`output`, a `LoadSharing` name; default `"internal"`).

    For the max-based `"external"` / `"internal"` the smooth stand-in is the
    log-sum-exp of every planet's share $N F_n / \\sum F$ at every saved
    instant at `temperature` (default 1e-3): below the maximum by at most
    $T \\log n$ and with a continuous gradient where the maximising planet or
    instant changes. `temperature=0` uses the maximum itself.
    """

    output: str = eqx.field(static=True, default="internal")
    temperature: float = eqx.field(static=True, default=1e-3)
    dynamic: ClassVar[bool] = True

    def __check_init__(self):
        if self.output not in OUTPUTS:
            raise ValueError(f"output={self.output!r} is invalid: it must be one of {list(OUTPUTS)}.")
        if not (math.isfinite(self.temperature) and self.temperature >= 0):
            raise ValueError(f"temperature={self.temperature!r} is invalid: it must be finite and >= 0.")

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return f"{self.output} coefficient"

    @property
    def unit(self):
        return "-"

    def value(self, system, ctx):
        return getattr(ctx.load_sharing, self.output)

    def value_and_smooth(self, system, ctx):
        return self.value(system, ctx), self.smooth(system, ctx)

    def smooth(self, system, ctx):
        ls = ctx.load_sharing
        assert ls is not None  # a dynamic term
        if self.output not in ("external", "internal") or self.temperature == 0:
            return self.value(system, ctx)
        f = ls.simulation.mesh_forces_sun if self.output == "external" else ls.simulation.mesh_forces_ring
        shares = f.shape[-1] * f / jnp.sum(f, axis=-1, keepdims=True)
        return smooth_max(shares, self.temperature)


class RobustCoefficient(Term):
    """The `q` quantile (default 0.95) of a coefficient over a tolerance distribution.

    `jaxgear.robust_coefficient` with common random numbers (`key`): a
    smooth function of the design (Harrell–Davis quantile). Costs
    `n_samples` solves per evaluation.
    """

    tolerances: tuple[Tolerance, ...] = eqx.field(static=True)
    n_samples: int = eqx.field(static=True)
    key: jax.Array
    q: float = eqx.field(static=True, default=0.95)
    output: str = eqx.field(static=True, default="internal")
    chunk_size: int = eqx.field(static=True, default=16)

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return f"p{100 * self.q:g} {self.output} coefficient"

    @property
    def unit(self):
        return "-"

    def value(self, system, ctx):
        return robust_coefficient(
            system,
            self.tolerances,
            self.n_samples,
            self.key,
            q=self.q,
            output=self.output,
            chunk_size=self.chunk_size,
            **({} if ctx.options is None else ctx.options.keywords()),
        )


class SleeveMass(Term):
    """Mass of the sleeve wall (kg): $\\rho \\pi (R_o^2 - (R_o - t)^2) H$ (the flange not included)."""

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return "sleeve mass"

    @property
    def unit(self):
        return "kg"

    def value(self, system, ctx):
        r_o = system.gears.ring.rim_radius
        t, h = system.ring_structure.sleeve_thickness, system.ring_structure.sleeve_height
        return system.material.density * jnp.pi * (r_o**2 - (r_o - t) ** 2) * h


class SleeveStress(Term):
    """Peak von Mises stress in the sleeve (Pa) under the nominal mesh force mid-way between bolts.

    Smooth stand-in: the Kreisselmeier–Steinhauser aggregate of the sampled
    stresses (`jaxgear.RingStress.sleeve_smooth`), at most 2 % above the
    peak and usually far less.
    """

    reads_ring_stress: ClassVar[bool] = True

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return "sleeve stress"

    @property
    def unit(self):
        return "Pa"

    def value(self, system, ctx):
        return _ring_stress(system, ctx).sleeve

    def smooth(self, system, ctx):
        return _ring_stress(system, ctx).sleeve_smooth

    def value_and_smooth(self, system, ctx):
        r = _ring_stress(system, ctx)  # one solid-ring solve for both
        return r.sleeve, r.sleeve_smooth


class RimStress(Term):
    """Peak von Mises stress in the rim (Pa) under the nominal mesh force mid-way between bolts (smooth stand-in as `SleeveStress`)."""

    reads_ring_stress: ClassVar[bool] = True

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return "rim stress"

    @property
    def unit(self):
        return "Pa"

    def value(self, system, ctx):
        return _ring_stress(system, ctx).rim

    def smooth(self, system, ctx):
        return _ring_stress(system, ctx).rim_smooth

    def value_and_smooth(self, system, ctx):
        r = _ring_stress(system, ctx)  # one solid-ring solve for both
        return r.rim, r.rim_smooth


class RingDeflection(Term):
    """Deflection of the ring structure along the line of action under the nominal mesh force (m)."""

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return "ring deflection"

    @property
    def unit(self):
        return "m"

    def value(self, system, ctx):
        return ring_deflection(system)


class RingMeshStiffness(Term):
    """Cycle-mean ring–planet mesh stiffness mid-way between bolts (N/m)."""

    positive: ClassVar[bool] = True

    @property
    def name(self):
        return "ring-mesh stiffness"

    @property
    def unit(self):
        return "N/m"

    def value(self, system, ctx):
        return ring_mesh_stiffness(system)


class ContactMargin(Term):
    """The smallest mesh force over the steady-state window per nominal mesh force (-), `mesh` "sun" or "ring".

    Below 0 a mesh of the linear contact model is in tension at some instant:
    its teeth would separate (use `Limit(ContactMargin(), lower=...)` with a
    positive margin for "no contact loss").
    """

    mesh: str = eqx.field(static=True, default="ring")
    dynamic: ClassVar[bool] = True

    def __check_init__(self):
        if self.mesh not in ("sun", "ring"):
            raise ValueError(f"mesh={self.mesh!r} is invalid: it must be 'sun' or 'ring'.")

    @property
    def name(self):
        return f"{self.mesh}-mesh contact margin"

    @property
    def unit(self):
        return "-"

    def value(self, system, ctx):
        ls = ctx.load_sharing
        assert ls is not None  # a dynamic term
        f = ls.simulation.mesh_forces_sun if self.mesh == "sun" else ls.simulation.mesh_forces_ring
        return jnp.min(f) / nominal_mesh_force(system)


class FrequencyMargin(Term):
    """Smallest $|f_n - h f_m| / (h f_m)$ over the natural frequencies and the first `harmonics` mesh harmonics (-).

    Natural frequencies of the stage at rest with the meshes at their
    cycle-mean stiffness (`jaxgear.modes`); $f_m$ the mesh frequency at the
    operating speed.
    """

    harmonics: int = eqx.field(static=True, default=3)

    def __check_init__(self):
        if not (isinstance(self.harmonics, int) and self.harmonics >= 1):
            raise ValueError(f"harmonics={self.harmonics!r} is invalid: it must be an integer >= 1.")

    @property
    def name(self):
        return "frequency margin"

    @property
    def unit(self):
        return "-"

    def value(self, system, ctx):
        m, k = stage_matrices(lumped_stage(system))
        w2 = jnp.linalg.eigvalsh(k / jnp.sqrt(jnp.outer(jnp.asarray(m), jnp.asarray(m))))
        f_n = jnp.sqrt(jnp.maximum(w2, 0.0)) / (2 * jnp.pi)
        f_m = system.gears.ring.n_teeth * carrier_speed(system) / (2 * jnp.pi)
        h = jnp.arange(1, self.harmonics + 1, dtype=f_n.dtype) * f_m
        return jnp.min(jnp.abs(f_n[:, None] - h[None, :]) / h[None, :])


class Limit(eqx.Module):
    """A constraint on a term: `term` <= `upper` or `term` >= `lower` (the term's units).

    Its relative form $g \\le 0$: $(v - u)/|u|$ or $(l - v)/|l|$ ($v/u - 1$ and $1 - v/l$
    for positive limits; a limit must be non-zero, and > 0 on a `positive` term).
    """

    term: Term
    upper: float | None = eqx.field(static=True, default=None)
    lower: float | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        if not isinstance(self.term, Term):
            raise ValueError(f"term={self.term!r} is invalid: it must be a jaxgear design term.")
        if (self.upper is None) == (self.lower is None):
            raise ValueError(
                f"Limit(upper={self.upper!r}, lower={self.lower!r}) is invalid: give exactly one of them."
            )
        bound = self.upper if self.upper is not None else self.lower
        assert bound is not None
        which = "upper" if self.upper is not None else "lower"
        if not (math.isfinite(bound) and bound != 0):
            raise ValueError(f"{which}={bound!r} is invalid: it must be finite and non-zero.")
        if self.term.positive and not bound > 0:
            raise ValueError(
                f"{which}={bound!r} is invalid: the {self.term.name} is positive, so its limit must be > 0 "
                f"({self.term.unit})."
            )

    @property
    def name(self) -> str:
        if self.upper is not None:
            return f"{self.term.name} <= {self.upper:g} {self.term.unit}"
        return f"{self.term.name} >= {self.lower:g} {self.term.unit}"

    def residual(self, value):
        """$g$: <= 0 where the constraint holds."""
        if self.upper is not None:
            return (value - self.upper) / abs(self.upper) if self.upper < 0 else value / self.upper - 1.0
        assert self.lower is not None
        return (self.lower - value) / abs(self.lower) if self.lower < 0 else 1.0 - value / self.lower
