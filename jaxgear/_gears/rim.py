"""The root compliance of a tooth on its rim: an elastic annulus loaded under the tooth's root.

The tooth's root section (arc $s_f = 2 r_f \\theta_f$ of the root circle $r_f$)
passes the contact force into the gear body as Sainsot, Velex & Duverger
(2004) assume it does: a uniform normal stress (the force's component along
the tooth axis), a normal stress linear across the section (its moment about
the root point) and a uniform shear stress (its component across the axis).
Sainsot et al. solved that load on a disc with a bore by Muskhelishvili's
method and fitted the result for external gears (`tooth.sainsot_coefficient`).
Here the same load is solved on the rim of the gear as an annulus in plane
strain or plane stress, $r_f$ to `held_radius`, held (zero displacement) at
`held_radius`: a ring gear's rim held at its outer radius (a ring gear in a
rigid housing), or an external gear's rim held at its bore.

Per circumferential harmonic $n$ the annulus is solved exactly: Michell's
general solution (Barber, *Elasticity*, 3rd ed., ch. 9), here as
displacements with $\\kappa = 3 - 4\\nu$ (plane strain) or
$(3 - \\nu)/(1 + \\nu)$ (plane stress), for the set
$u_r = U(r)\\cos n\\theta$, $u_\\theta = V(r)\\sin n\\theta$:

- $n \\ge 2$: $(U, V) = (n + 1 - \\kappa, -(n + 1 + \\kappa))\\,r^{n+1}$, $(1, -1)\\,r^{n-1}$,
  $(n + \\kappa - 1, n - 1 - \\kappa)\\,r^{1-n}$, $(1, 1)\\,r^{-n-1}$;
- $n = 1$: $(2 - \\kappa, -(2 + \\kappa))\\,r^2$, $(1, -1)$ (a translation),
  $(\\ln r - 1/\\kappa, -\\ln r)$ (the resultant force), $(1, -1)\\,r^{-2}$;
- $n = 0$: $U = A r + B/r$ (Lamé) and $V = C r + D/r$ (torsion);

(each checked against Navier's equations symbolically in deriving them). Four
constants per harmonic meet $U = V = 0$ at the held radius and the load's
stress amplitudes at $r_f$; the antisymmetric set ($\\sin$, $-\\cos$) has the
same stiffness. The compliance is the load's work-conjugate displacement,
$\\int t \\cdot u\\, ds$, summed over `harmonics` harmonics: the series of
the linear stress converges as $1/N^2$ (the default 4096 is within 2e-4
of 8192 on the paper's ring).

Checked against the 2-D finite-element gear with its loaded tooth made rigid
(`jaxgear.fe.tooth_compliance(..., rigid_tooth=True)`, `docs/validation.md` N):
the paper's ring (z = 162, rim 21 mm held at its outer radius) 1.06-1.11 of
the FE at five load positions; external z = 20, 48, 100 held at the bore
$r_f/2$: 0.88-1.05 (Sainsot's fit: 0.98-1.11).
"""

import jax
import jax.numpy as jnp

from .._core.program import program

RIM_HARMONICS = 4096  # harmonics summed (static); the tail falls as 1/N^2


def _power_rows(a, b, lam_power, n, kappa, r, ref):
    # (U, V, sigma_rr, sigma_rtheta) at r of (U, V) = (a, b) (r/ref)^L, shear modulus 1.
    p = (r / ref) ** lam_power
    lam = (3.0 - kappa) / (kappa - 1.0)  # Lame's lambda / mu
    srr = (lam * (a * (lam_power + 1.0) + n * b) + 2.0 * a * lam_power) * p / r
    srt = (-n * a + (lam_power - 1.0) * b) * p / r
    return jnp.stack([a * p, b * p, srr, srt])


def _inverse2(m):
    # The inverse of a 2 x 2 matrix, written out.
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    return jnp.stack([jnp.stack([m[1, 1], -m[0, 1]]), jnp.stack([-m[1, 0], m[0, 0]])]) / det


def _flexibility(columns_at_held, columns_at_load, held_outside):
    # The (U, V) at the loaded radius per unit (sigma_rr, sigma_rtheta) there, the held radius fixed.
    # Each argument: (4 rows U, V, srr, srt) x (4 solutions: two referred to the outer radius, then
    # two to the inner one, each of size 1 at its own radius). With A the pair referred to the held
    # radius (well conditioned there: its 2 x 2 block's determinant is 2 kappa or 1/kappa) and B the
    # other: c_A = -H_A^-1 H_B c_B from the held rows, then the loaded rows' stress. No pivoting
    # needed, so the solve is elementwise arithmetic (no loop in the program).
    def split(m):
        outer, inner = m[:, :2], m[:, 2:]
        return jnp.where(held_outside, outer, inner), jnp.where(held_outside, inner, outer)

    (h_a, h_b), (l_a, l_b) = split(columns_at_held), split(columns_at_load)
    x = _inverse2(h_a[:2]) @ h_b[:2]
    return (l_b[:2] - l_a[:2] @ x) @ _inverse2(l_b[2:] - l_a[2:] @ x)


def _harmonic_flexibility(n, rho, kappa):
    # n >= 2 (float): the 2 x 2 flexibility at r = 1, held at r = rho.
    lo, hi = jnp.minimum(1.0, rho), jnp.maximum(1.0, rho)
    one = jnp.ones_like(n)

    def columns(r):
        return jnp.stack(
            [
                _power_rows(n + 1.0 - kappa, -(n + 1.0 + kappa), n + 1.0, n, kappa, r, hi),
                _power_rows(one, -one, n - 1.0, n, kappa, r, hi),
                _power_rows(n + kappa - 1.0, n - 1.0 - kappa, 1.0 - n, n, kappa, r, lo),
                _power_rows(one, one, -n - 1.0, n, kappa, r, lo),
            ],
            axis=1,
        )

    return _flexibility(columns(rho), columns(1.0), rho > 1.0)


def _first_harmonic_flexibility(rho, kappa):
    lo = jnp.minimum(1.0, rho)

    def columns(r):
        log_r = jnp.log(r / lo)
        resultant = jnp.stack(
            [log_r - 1.0 / kappa, -log_r, (kappa + 3.0) / (kappa * r), -(kappa - 1.0) / (kappa * r)]
        )
        return jnp.stack(
            [
                _power_rows(2.0 - kappa, -(2.0 + kappa), 2.0, 1.0, kappa, r, jnp.maximum(1.0, rho)),
                _power_rows(1.0, -1.0, 0.0, 1.0, kappa, r, 1.0),
                resultant,
                _power_rows(1.0, -1.0, -2.0, 1.0, kappa, r, lo),
            ],
            axis=1,
        )

    return _flexibility(columns(rho), columns(1.0), rho > 1.0)


def _mean_flexibilities(rho, kappa):
    # n = 0: radial U = A r + B/r (sigma_rr = 2(lam + 1) A - 2 B/r^2) and torsion V = C r + D/r
    # (sigma_rtheta = -2 D/r^2), held at rho, unit stress at r = 1: U(1) and V(1).
    lam = (3.0 - kappa) / (kappa - 1.0)
    # A rho + B/rho = 0, 2(lam + 1) A - 2 B = 1.
    a = 1.0 / (2.0 * (lam + 1.0) + 2.0 * rho**2)
    radial = a * (1.0 - rho**2)
    # C rho + D/rho = 0, -2 D = 1.
    d = -0.5
    torsion = -d / rho**2 + d
    return radial, torsion


@program  # one compiled program (called eagerly, its thousands of small ops cost seconds)
def rim_root_compliances(rho, theta_p, kappa, harmonics: int = RIM_HARMONICS):
    """Dimensionless compliances of an annulus under a root section's three stress fields.

    The annulus runs from the loaded radius 1 to `rho` (the held radius over
    the loaded one: > 1 for a ring gear's rim held outside, < 1 for an external
    gear's held at its bore), shear modulus 1; the load acts on the arc
    $|\\theta| \\le$ `theta_p` of the loaded circle.

    **Returns:** `(c_rr, c_tt, c_tm, c_mm)`: with $\\mu$ the shear modulus (Pa),
    $r_f$ the loaded radius (m), a force of components $R$ along the tooth
    axis and $T$ across it (N per metre of face) and moment $M$ about the root
    point (N m per metre), the root section moves along the force by

    $$\\delta = \\frac{1}{\\mu}\\Big[c_{rr} R^2 + c_{tt} T^2 + 2 c_{tm} T \\frac{M}{r_f}
    + c_{mm} \\Big(\\frac{M}{r_f}\\Big)^2\\Big]$$

    per unit force, the sign of $M$ taken so that positive $M$ presses the
    section into the rim on the side towards which $T$ points.
    """
    rho, theta_p, kappa = jnp.asarray(rho), jnp.asarray(theta_p), jnp.asarray(kappa)
    sign = jnp.where(rho < 1.0, 1.0, -1.0)  # stress = traction (outer surface) or its negative (inner)
    n = jnp.arange(2, harmonics + 1, dtype=jnp.result_type(float))
    g_high = jax.vmap(_harmonic_flexibility, in_axes=(0, None, None))(n, rho, kappa)
    g = jnp.concatenate([_first_harmonic_flexibility(rho, kappa)[None], g_high], axis=0)
    n = jnp.concatenate([jnp.ones((1,), n.dtype), n])
    x = n * theta_p
    # Fourier coefficients on the unit circle, per unit resultant: the uniform stress 1/(2 theta_p)
    # (cos n theta; mean 1/(2 pi)) and the linear one, 12 theta/(2 theta_p)^3 per unit moment (sin).
    uniform = 2.0 * jnp.sin(x) / (n * jnp.pi) / (2.0 * theta_p)
    linear = 24.0 / (jnp.pi * (2.0 * theta_p) ** 3) * (jnp.sin(x) - x * jnp.cos(x)) / n**2
    mean = 1.0 / (2.0 * jnp.pi)
    radial0, torsion0 = _mean_flexibilities(rho, kappa)
    # Radial: the symmetric set, stress amplitude sign * t.
    c_rr = 2.0 * jnp.pi * mean**2 * sign * radial0 + jnp.pi * jnp.sum(uniform**2 * sign * g[:, 0, 0])

    # Shear and moment: the antisymmetric set, as the symmetric one with the tangential amplitude negated.
    def odd(kt, km):
        d, e = km * linear, kt * uniform
        s = sign * jnp.stack([d, -e], axis=-1)
        uv = jnp.einsum("nij,nj->ni", g, s)
        return 2.0 * jnp.pi * (kt * mean) ** 2 * sign * torsion0 + jnp.pi * jnp.sum(
            d * uv[:, 0] - e * uv[:, 1]
        )

    c_tt, c_mm = odd(1.0, 0.0), odd(0.0, 1.0)
    c_tm = 0.5 * (odd(1.0, 1.0) - c_tt - c_mm)
    return c_rr, c_tt, c_tm, c_mm


def rim_root_compliance(coefficients, alpha1, lever, shear_modulus, face_width):
    """The root section's motion along a unit normal force (m/N) from `rim_root_compliances`' coefficients.

    `alpha1`: the force's angle to the normal of the tooth axis (rad); `lever`:
    $M / (r_f T)$, the height over the root circle where the force's line meets
    the axis, over $r_f$, signed as `rim_root_compliances` says; `shear_modulus`
    (Pa); `face_width` (m).
    """
    c_rr, c_tt, c_tm, c_mm = coefficients
    ca, sa = jnp.cos(alpha1), jnp.sin(alpha1)
    return (sa**2 * c_rr + ca**2 * (c_tt + 2.0 * c_tm * lever + c_mm * lever**2)) / (
        shear_modulus * face_width
    )
