"""Curved Timoshenko beam: exact transfer matrices, bolted rings, free rings, arcs.

An in-plane circular beam of centroidal radius $R$, radial thickness $h$,
width $b$ (rectangular section, $A = bh$, $I = bh^3/12$, shear coefficient
$\\kappa$). Along the angle $\\theta$ the state is
$z = (u, w, \\varphi, N, V, M)$: circumferential and radial (outward)
displacement, section rotation, hoop force, radial shear force, moment.
Strains: $\\varepsilon = (u' + w)/R$, $\\gamma = (w' - u)/R + \\varphi$,
$\\kappa_b = \\varphi'/R$; virtual work gives the equilibrium
$N' = -V$, $V' = N$, $M' = RV$. The first-order system $z' = A z$ has
constant coefficients, so the transfer matrix over an arc of angle $\\beta$ is
exactly $T(\\beta) = e^{A\\beta}$: no discretisation, valid for any span and
for $\\beta = 0$, and differentiable (a fixed scaling-and-squaring series, `_expm`).

Nondimensional form (used internally, fine in float32): lengths by $R$,
forces by $EI/R^2$, moments by $EI/R$; then
$A$ depends only on $\\lambda_a = I/(AR^2)$ and $\\lambda_s = EI/(\\kappa G A R^2)$.

A point load $(F_r, F_t, M)$ (radial outward, tangential in $+\\theta$,
moment counter-clockwise) makes the jumps $N^+ = N^- - F_t$,
$V^+ = V^- - F_r$, $M^+ = M^- - M$.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._core.checks import as_float, require_positive
from .._core.custom_types import Array, Scalar
from .._core.linalg import solve
from .._gears.material import Material


class RingSection(eqx.Module):
    """Circular curved-beam geometry and material.

    **Arguments:**

    - `radius` $R$ of the centroidal axis (m).
    - `thickness` $h$, radial (m).
    - `width` $b$, axial (m).
    - `material`.
    - `shear_coefficient` $\\kappa$ (-, 5/6 for a rectangle).
    """

    radius: Array = eqx.field(converter=as_float)
    thickness: Array = eqx.field(converter=as_float)
    width: Array = eqx.field(converter=as_float)
    material: Material
    shear_coefficient: Array = eqx.field(converter=as_float, default=5.0 / 6.0)

    def __check_init__(self):
        require_positive("radius", self.radius)
        require_positive("thickness", self.thickness)
        require_positive("width", self.width)
        require_positive("shear_coefficient", self.shear_coefficient)

    @property
    def bending_stiffness(self) -> Scalar:
        """$EI = E b h^3 / 12$ (N·m²)."""
        return self.material.youngs_modulus * self.width * self.thickness**3 / 12.0

    @property
    def extension_ratio(self) -> Scalar:
        """$\\lambda_a = I/(AR^2) = h^2/(12R^2)$."""
        return self.thickness**2 / (12.0 * self.radius**2)

    @property
    def shear_ratio(self) -> Scalar:
        """$\\lambda_s = EI/(\\kappa G A R^2)$."""
        m = self.material
        return m.youngs_modulus * self.extension_ratio / (self.shear_coefficient * m.shear_modulus)

    def scale_compliance(self, c_hat):
        """Nondimensional compliance (rows $w,u,\\varphi$; columns $F_r,F_t,M$) to SI."""
        r, ei = self.radius, self.bending_stiffness
        sq = jnp.stack([r, r, jnp.ones_like(r)])
        sp = jnp.stack([r**2, r**2, r]) / ei
        return sq[:, None] * c_hat * sp[None, :]


def state_matrix(section: RingSection) -> Array:
    """The constant $6\\times 6$ matrix $A$ of $z' = Az$ (nondimensional)."""
    la, ls = section.extension_ratio, section.shear_ratio
    one, zero = jnp.ones_like(la), jnp.zeros_like(la)
    rows = [
        [zero, -one, zero, la, zero, zero],  # u' = la N - w
        [one, zero, -one, zero, ls, zero],  # w' = u - phi + ls V
        [zero, zero, zero, zero, zero, one],  # phi' = M
        [zero, zero, zero, zero, -one, zero],  # N' = -V
        [zero, zero, zero, one, zero, zero],  # V' = N
        [zero, zero, zero, zero, one, zero],  # M' = V
    ]
    return jnp.stack([jnp.stack(r) for r in rows])


_SQUARINGS = 6
_TAYLOR_TERMS = 14


def _expm(m):
    # Matrix exponential by fixed scaling and squaring with a Taylor series.
    # For the curved-beam matrix, ||A beta||_1 <= (2 + lambda_a + lambda_s) beta
    # <= 13 for beta <= 2 pi and h/R <= 0.5, so ||A beta / 2^6|| <= 0.21 and 14
    # terms leave a truncation error below 1e-22: exact in float64, and far
    # cheaper to compile and differentiate than a general Pade expm.
    # Loops, not unrolled code: the same products in the same order, a twentieth
    # of the compiled program (this runs once per solve, outside the ODE loop).
    x = m / 2.0**_SQUARINGS
    eye = jnp.eye(m.shape[-1], dtype=m.dtype)

    def horner(i, result):
        k = _TAYLOR_TERMS - i
        return eye + (x @ result) / k.astype(m.dtype)

    result = jax.lax.fori_loop(0, _TAYLOR_TERMS, horner, eye)
    return jax.lax.fori_loop(0, _SQUARINGS, lambda _, r: r @ r, result)


def transfer_matrix(section: RingSection, angle) -> Array:
    """Exact field transfer matrix $T(\\beta) = e^{A\\beta}$ over an arc of `angle` $\\beta$ (rad).

    Valid for $|\\beta| \\le 2\\pi$ and $h/R \\le 0.5$ (see `_expm`).
    """
    return _expm(state_matrix(section) * angle)


# Indices into the state z = (u, w, phi, N, V, M).
_U, _W, _PHI, _N, _V, _M = range(6)
# Order of generalised loads and displacements in the returned compliances.
_DISP_ROWS = (_W, _U, _PHI)


def arc_compliance(section: RingSection, angle) -> Array:
    """Tip compliance of a circular arc clamped at $\\theta = 0$, free at $\\theta = \\beta$.

    **Returns:** $3\\times3$ matrix (SI), rows $(w, u, \\varphi)$ at the tip,
    columns the tip loads $(F_r, F_t, M)$.
    """
    t = transfer_matrix(section, angle)
    forces = jnp.array([_N, _V, _M])
    # z(beta-) = T z0 with z0 = (0, 0, 0, N0, V0, M0); the free end needs
    # (N, V, M)(beta-) = (F_t, F_r, M).
    t_ff = t[forces][:, forces]
    t_df = t[jnp.array(_DISP_ROWS)][:, forces]
    load_to_end = jnp.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    c_hat = t_df @ solve(t_ff, load_to_end)
    return section.scale_compliance(c_hat)


def bolted_ring_compliance(section: RingSection, n_bolts: int, angle) -> Array:
    """Compliance of a closed ring on `n_bolts` equally spaced bolts, loaded at `angle`.

    Bolts at $\\theta_j = 2\\pi j/n_b$ hold $u = w = 0$ and leave the rotation
    free (paper §III.B, Fig. 4b). A load $(F_r, F_t, M)$ acts at `angle`
    $\\theta \\in [0, 2\\pi/n_b]$ from bolt 0 (periodicity covers the rest);
    `angle` may be an array of any shape (the bolt equations are the same for
    every load position, so they are eliminated once for all of them).

    **Returns:** `angle.shape + (3, 3)`: the load point's $(w, u, \\varphi)$
    per unit $(F_r, F_t, M)$ (SI); symmetric (Maxwell–Betti).
    """
    span = 2.0 * jnp.pi / n_bolts
    angle = jnp.mod(jnp.asarray(angle, dtype=jnp.result_type(angle, section.radius)), span)
    shape = angle.shape
    theta = angle.reshape(-1)
    k = theta.shape[0]
    n_unknown = 4 + 2 * (n_bolts - 1)
    dtype = theta.dtype
    # Start just after bolt 0: u = w = 0; phi0, N0, V0, M0 unknown (columns 0-3),
    # then the reactions of bolts 1..n_b-1 (two columns each).
    z0 = jnp.zeros((6, n_unknown), dtype=dtype)
    z0 = z0.at[_PHI, 0].set(1.0).at[_N, 1].set(1.0).at[_V, 2].set(1.0).at[_M, 3].set(1.0)
    # The load's jumps (columns F_r, F_t, M), applied at theta and carried to bolt 1.
    jumps = jnp.zeros((6, 3), dtype=dtype).at[_V, 0].set(-1.0).at[_N, 1].set(-1.0).at[_M, 2].set(-1.0)
    to_load = jax.vmap(lambda a: transfer_matrix(section, a))(theta)  # (k, 6, 6)
    past_load = jax.vmap(lambda a: transfer_matrix(section, span - a))(theta)
    t_span = transfer_matrix(section, span)
    load_cols = jnp.einsum("kij,jc->ikc", past_load, jumps).reshape(6, 3 * k)
    # The unknowns cross the whole first span: T(span - theta) T(theta) = T(span).
    z = jnp.concatenate([t_span @ z0, load_cols], axis=1)

    def past_bolt(z, j):
        # Bolt j: record u = w = 0, apply its unknown reactions, cross one span.
        eqs = jnp.stack([z[_U], z[_W]])
        z = z.at[_V, 4 + 2 * j].add(-1.0).at[_N, 5 + 2 * j].add(-1.0)
        return t_span @ z, eqs

    z, bolt_eqs = jax.lax.scan(past_bolt, z, jnp.arange(n_bolts - 1))
    equations = list(bolt_eqs.reshape(-1, z.shape[1]))
    # Closure at bolt 0 (approached from below 2 pi): u = w = 0, phi and M
    # continuous (the load columns start from zero).
    equations += [z[_U], z[_W], z[_PHI] - jnp.pad(z0[_PHI], (0, 3 * k)), z[_M] - jnp.pad(z0[_M], (0, 3 * k))]
    e = jnp.stack(equations)
    x = solve(e[:, :n_unknown], -e[:, n_unknown:]).reshape(n_unknown, k, 3)
    at_load = jnp.einsum("kij,jn->kin", to_load, z0)[:, jnp.array(_DISP_ROWS)]  # (k, 3, n_unknown)
    c_hat = jnp.einsum("kdn,nkc->kdc", at_load, x)
    return section.scale_compliance(c_hat).reshape(shape + (3, 3))


def free_ring_response(section: RingSection, angles, loads) -> Array:
    """Displacements of a free closed ring under self-equilibrated point loads.

    **Arguments:**

    - `angles`, shape `(k,)`, sorted ascending in $[0, 2\\pi)$ with `angles[0] == 0` (add zero loads where displacements are wanted).
    - `loads`, shape `(k, 3)`, rows $(F_r, F_t, M)$ in N and N·m. The loads must be self-equilibrated.

    Rigid-body motion is removed by the gauge $u = w = \\varphi = 0$ at
    $\\theta = 0$; quantities such as diameter changes do not depend on it.

    **Returns:** shape `(k, 3)`, rows $(w, u, \\varphi)$ at each angle (m, m, rad).
    """
    r, ei = section.radius, section.bending_stiffness
    scale = jnp.stack([r**2, r**2, r]) / ei
    loads_hat = loads * scale
    k = angles.shape[0]
    z = jnp.zeros((6, 4), dtype=loads_hat.dtype)  # cols: N0, V0, M0, loads
    z = z.at[_N, 0].set(1.0).at[_V, 1].set(1.0).at[_M, 2].set(1.0)
    records = []
    ends = jnp.concatenate([angles[1:], jnp.array([2.0 * jnp.pi])])
    for i in range(k):
        records.append(z)
        jump = jnp.zeros((6,), dtype=z.dtype)
        z = jnp.asarray(z)
        jump = jump.at[_N].set(-loads_hat[i, 1]).at[_V].set(-loads_hat[i, 0]).at[_M].set(-loads_hat[i, 2])
        z = z.at[:, 3].add(jump)
        z = transfer_matrix(section, ends[i] - angles[i]) @ z
    # Closure: displacements return to the gauge at 2 pi.
    disp = jnp.array([_U, _W, _PHI])
    x = solve(z[disp][:, :3], -z[disp][:, 3])
    coeff = jnp.concatenate([x, jnp.ones((1,), dtype=x.dtype)])
    out = jnp.stack([rec[jnp.array(_DISP_ROWS)] @ coeff for rec in records])
    return out * jnp.stack([r, r, jnp.ones_like(r)])
