"""Compliances of one tooth and of the Hertzian contact, by the potential-energy method.

Per tooth pair in contact the compliances add in series (paper §III.A):

$$\\frac{1}{k} = \\frac{1}{k_h} + \\sum_{\\text{gears}} \\Big(\\frac{1}{k_b} + \\frac{1}{k_s} + \\frac{1}{k_a} + \\frac{1}{k_f}\\Big)$$

- Hertz: $k_h = \\pi E B / (4(1-\\nu^2))$ (Yang & Lin 1987).
- Bending, shear, axial compression: the tooth is a non-uniform cantilever
  along its axis $\\xi$ (from the root section towards the tip), loaded at the
  contact point by the unit normal force at angle $\\alpha_1$ to the normal of
  the tooth axis (Tian 2004):
  $1/k_b = \\int_0^{\\xi_c} [\\cos\\alpha_1(\\xi_c-\\xi) - \\sin\\alpha_1 h_c]^2/(E I)\\,d\\xi$,
  $1/k_s = \\int_0^{\\xi_c} 1.2\\cos^2\\alpha_1/(G A)\\,d\\xi$,
  $1/k_a = \\int_0^{\\xi_c} \\sin^2\\alpha_1/(E A)\\,d\\xi$,
  with $I = (2h)^3B/12$ and $A = 2hB$, $h(\\xi)$ the half-thickness.
- Fillet foundation of external gears: Sainsot, Velex & Duverger (2004).
  The ring's foundation is its flexible rim (`jaxgear.ring_structural_stiffness`),
  not this term; with `ToothModel(ring_root="rim")` (a ring held at its rim's
  outer radius, `rigid_ring=True`) it is the rim's own root compliance, an
  annulus under Sainsot's root stresses solved exactly (`rim.py`).

Tooth shape (`ToothModel.profile`):

- `"generated"` (default): the tooth as it is cut (`profile.py`): the
  involute down to the form circle, then the trochoidal fillet of the
  cutter's tip rounding down to the root circle (ISO 53 rack for external
  gears, a pinion-type cutter for internal ones). The beam is clamped at the
  root circle's chord between the fillets (internal teeth: at the fillet's
  deepest section, just past that chord; `_deepest_fillet_point`); Sainsot's
  $\\theta_f$ is the tooth's half-angle where the fillet leaves the root circle.
- `"involute"` (the simplification of the paper's sources): external tooth,
  a radial flank from the root circle up to the base circle when the root is
  below it ($z \\lesssim 41$ for the standard rack), then the involute; when
  the root is above the base circle the involute starts at the root circle.
  Internal tooth: the involute from the contact point to the root circle.

Internal teeth thicken towards their root (Chen & Shao 2013, Liang, Zuo &
Pandey 2014): $\\alpha_1 = \\alpha_c + \\beta_c$ instead of the external
$\\alpha_c - \\beta_c$.

Plane strain or plane stress (`ToothModel.plane`): bending, axial and
foundation terms take $E' = E/(1-\\nu^2)$ in plane strain, $E$ in plane stress;
shear takes $G$ in both; the Hertz term keeps its own constants. `"auto"` (the
default) is plane strain when the face is at least `WIDE_FACE` modules wide
($B \\ge 5m$, more than twice the tooth height, so the face is not free to
contract), plane stress below. The default `ToothModel()` (generated, auto) is
the one checked against the 2-D finite-element tooth (`docs/validation.md` N);
`ToothModel("involute", "stress")` is the paper's sources' model.

Integrals: fixed-order Gauss–Legendre quadrature per segment, smooth on
every segment (fillet: in the cutter's roll angle; involute: in the pressure
angle).
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._core.quadrature import integrate
from .gear import SpurGear
from .material import Material
from .profile import fillet
from .rim import rim_root_compliance, rim_root_compliances

WIDE_FACE = 5.0  # plane strain from B = 5 m up ("auto")
PROFILES = ("generated", "involute")
PLANES = ("auto", "strain", "stress")
RING_ROOTS = ("structure", "rim")


class ToothModel(eqx.Module):
    """How a tooth is modelled by the potential-energy method (all static; module docstring).

    **Arguments:**

    - `profile`: `"generated"` (default; the cut tooth: involute, trochoidal fillet) or
      `"involute"` (the involute or a radial flank carried to the root circle).
    - `plane`: `"auto"` (default; plane strain for faces of at least `WIDE_FACE`
      modules), `"strain"` or `"stress"`.
    - `ring_root`: an internal tooth's root. `"structure"` (default): the
      ring's structure model carries its rim (`RingStructure`, in series with
      the teeth); with `rigid_ring=True` the rim is rigid. `"rim"`: the tooth's
      root compliance on its rim held at the rim's outer radius (`rim.py`: an
      annulus under Sainsot's root stresses), for a ring gear in a rigid
      housing; only with `rigid_ring=True` (beside a flexible ring structure the
      rim would count twice).
    """

    profile: str = eqx.field(static=True, default="generated")
    plane: str = eqx.field(static=True, default="auto")
    ring_root: str = eqx.field(static=True, default="structure")

    def __check_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"profile={self.profile!r} is invalid: it must be one of {PROFILES}.")
        if self.plane not in PLANES:
            raise ValueError(f"plane={self.plane!r} is invalid: it must be one of {PLANES}.")
        if self.ring_root not in RING_ROOTS:
            raise ValueError(f"ring_root={self.ring_root!r} is invalid: it must be one of {RING_ROOTS}.")

    def bending_modulus(self, gear: SpurGear, material: Material):
        """$E$ or $E/(1-\\nu^2)$ (Pa) for the bending and axial terms of `gear`."""
        e, nu = material.youngs_modulus, material.poisson_ratio
        strain = e / (1.0 - nu**2)
        if self.plane == "strain":
            return strain
        if self.plane == "stress":
            return e
        return jnp.where(gear.face_width >= WIDE_FACE * gear.module, strain, e)

    def kolosov(self, gear: SpurGear, material: Material):
        """Kolosov's $\\kappa$ (-): $3 - 4\\nu$ in plane strain, $(3 - \\nu)/(1 + \\nu)$ in plane stress."""
        nu = material.poisson_ratio
        strain, stress = 3.0 - 4.0 * nu, (3.0 - nu) / (1.0 + nu)
        if self.plane == "strain":
            return strain
        if self.plane == "stress":
            return stress
        return jnp.where(gear.face_width >= WIDE_FACE * gear.module, strain, stress)


# Sainsot, Velex & Duverger (2004), Table: X* = A/θf² + B hf² + C hf/θf + D/θf + E hf + F.
SAINSOT_COEFFICIENTS = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}


def sainsot_coefficient(name: str, theta_f, h_f):
    """Sainsot polynomial $X^*(h_f, \\theta_f)$ for $X \\in \\{L, M, P, Q\\}$.

    **Arguments:**

    - `theta_f`, half angle of the tooth root (rad).
    - `h_f`, $r_f / r_{int}$ (-).
    """
    a, b, c, d, e, f = SAINSOT_COEFFICIENTS[name]
    return a / theta_f**2 + b * h_f**2 + c * h_f / theta_f + d / theta_f + e * h_f + f


def hertz_compliance(material: Material, face_width):
    """$1/k_h = 4(1-\\nu^2)/(\\pi E B)$ (m/N)."""
    return 4.0 * (1.0 - material.poisson_ratio**2) / (jnp.pi * material.youngs_modulus * face_width)


def _involute_point(gear: SpurGear, alpha):
    # Radius, half-angle, position along the tooth axis (from the gear centre),
    # half-thickness and d(axis position)/d(alpha) of the flank point.
    r = gear.base_radius / jnp.cos(alpha)
    beta = gear.half_tooth_angle(alpha)
    sign = 1.0 if gear.internal else -1.0  # d beta / d alpha = sign * tan^2 alpha
    dx = r * jnp.tan(alpha) * jnp.cos(beta) - r * jnp.sin(beta) * sign * jnp.tan(alpha) ** 2
    return r, beta, r * jnp.cos(beta), r * jnp.sin(beta), dx


def _bisect(xi_of, p_small, p_large, target, steps: int = 64):
    # The parameter in [p_small, p_large] where the monotone xi_of reaches target (clipped to the ends).
    def step(_, bounds):
        lo, hi = bounds
        mid = 0.5 * (lo + hi)
        below = xi_of(mid) < target
        return jnp.where(below, mid, lo), jnp.where(below, hi, mid)

    lo, hi = jax.lax.fori_loop(0, steps, step, (p_small, p_large))
    inside = 0.5 * (lo + hi)
    return jnp.where(target >= xi_of(p_large), p_large, jnp.where(target <= xi_of(p_small), p_small, inside))


def _fillet_axis(cut, t):
    # Position along the tooth's centre line (from the gear centre) of the fillet at fraction t.
    radius, beta = cut.at(t)
    return radius * jnp.cos(beta)


def _deepest_fillet_point(cut, steps: int = 6):
    """Fraction of an internal tooth's fillet where it lies deepest in the rim (dx/dt = 0).

    An internal gear's root circle is concave towards its teeth, so the fillet, which
    leaves the root circle tangentially, first runs past the chord between the fillets'
    ends (x = r cos(beta) grows) before it turns towards the tip. The beam is clamped at
    the deepest section: integrating from t = 0 would count that stretch twice through
    |dx| and put a kink in the integrand (the quadrature then converged only
    algebraically, 3e-6 at order 16). Newton on dx/dt, which is nearly linear there (one
    loop: traced and compiled once).
    """
    one = jnp.ones_like(cut.phi_root)

    def slope(t):
        return jax.jvp(lambda u: _fillet_axis(cut, u), (t,), (one,))[1]

    def newton(_, t):
        g, dg = jax.jvp(slope, (t,), (one,))
        return t - g / dg

    t = jax.lax.fori_loop(0, steps, newton, jnp.zeros_like(cut.phi_root))
    return jnp.where(slope(jnp.zeros_like(t)) > 0, jnp.clip(t, 0.0, 1.0), 0.0)


def tooth_compliances(
    gear: SpurGear,
    material: Material,
    contact_radius,
    order: int = 16,
    model: ToothModel = ToothModel(),
    at: str = "contact",
):
    """Bending, shear, axial and (external only) fillet-foundation compliances of one tooth.

    **Arguments:**

    - `gear`: the `SpurGear`.
    - `material`: its `Material`.
    - `contact_radius`: radius of the contact point on this gear (m).
    - `order`: Gauss–Legendre order per segment (static).
    - `model`: the `ToothModel` (profile, plane strain or stress; static).
    - `at`: `"contact"` (default): the displacement of the contact point along
      the force, the energy method's compliance. `"axis"`: of the point where
      the force's line meets the tooth's centre line (by the unit-load method:
      the beam integrals stop there; the foundation, a rigid motion of the root
      section, moves every point of the line alike) — the quantity a
      finite-element tooth gives away from its contact singularity
      (`jaxgear.fe.tooth_compliance`). Not for gradients (its end is found by
      bisection).

    **Returns:** a dict of compliances (m/N) `bending`, `shear`, `axial`,
    `foundation` (for an internal gear zero, or with `ring_root="rim"` its rim's; `rim.py`), each for a unit normal force.
    """
    if at not in ("contact", "axis"):
        raise ValueError(f"at={at!r} is invalid: it must be 'contact' or 'axis'.")
    e, g, b = model.bending_modulus(gear, material), material.shear_modulus, gear.face_width
    alpha_c = gear.pressure_angle_at(contact_radius)
    _, beta_c, xc_abs, hc, _ = _involute_point(gear, alpha_c)
    rf = gear.root_radius
    rb = gear.base_radius
    generated = model.profile == "generated"

    if generated:
        cut = fillet(gear)
        theta_root = cut.root_half_angle
        t_deep = _deepest_fillet_point(cut) if gear.internal else 0.0
        x_root = _fillet_axis(cut, t_deep)
        alpha_form = gear.pressure_angle_at(cut.form_radius)
        alpha1 = alpha_c + beta_c if gear.internal else alpha_c - beta_c
        xi_c = (x_root - xc_abs) if gear.internal else (xc_abs - x_root)
        seg_inv = (alpha_c, alpha_form) if gear.internal else (alpha_form, alpha_c)
        seg_rad = None
    elif gear.internal:
        alpha1 = alpha_c + beta_c
        alpha_f = gear.pressure_angle_at(rf)
        theta_root = gear.half_tooth_angle(alpha_f)
        x_root = _involute_point(gear, alpha_f)[2]
        xi_c = x_root - xc_abs
        # Involute from the contact point (xi = xi_c) to the root (xi = 0).
        seg_inv = (alpha_c, alpha_f)
        seg_rad = None
    else:
        alpha1 = alpha_c - beta_c
        r_low = jnp.maximum(rf, rb)
        alpha_low = gear.pressure_angle_at(r_low)
        beta_low = gear.half_tooth_angle(alpha_low)
        x_root = rf * jnp.cos(beta_low)
        xi_c = xc_abs - x_root
        seg_inv = (alpha_low, alpha_c)
        seg_rad = (rf, r_low, beta_low)
        theta_root = beta_low

    ca, sa = jnp.cos(alpha1), jnp.sin(alpha1)

    def densities(xi, h):
        moment = ca * (xi_c - xi) - sa * hc
        inertia = (2.0 * h) ** 3 * b / 12.0
        area = 2.0 * h * b
        # Bending, shear and axial densities, stacked: one evaluation of the flank serves all three.
        return jnp.stack([moment**2 / (e * inertia), 1.2 * ca**2 / (g * area), sa**2 / (e * area)])

    xi_end = jnp.minimum(xi_c, xi_c - hc * jnp.tan(alpha1))  # where the force's line meets the axis

    def segment(f, xi_of, p_small, p_large, a, b):
        # The integral over one profile segment: [a, b] as given, or for at="axis" from its
        # small-xi end p_small to where xi reaches xi_end.
        if at == "contact":
            return integrate(f, a, b, order)
        p_cut = _bisect(xi_of, p_small, p_large, xi_end)
        return integrate(f, jnp.minimum(p_small, p_cut), jnp.maximum(p_small, p_cut), order)

    def xi_involute(alpha):
        x = _involute_point(gear, alpha)[2]
        return (x_root - x) if gear.internal else (x - x_root)

    def on_involute(alpha):
        _, _, x, h, dx = _involute_point(gear, alpha)
        return densities(xi_involute(alpha), h) * jnp.abs(dx)

    # The involute's small-xi end: the form circle (generated), the root (internal), r_low.
    inv_small = seg_inv[1] if gear.internal else seg_inv[0]
    parts = segment(on_involute, xi_involute, inv_small, alpha_c, seg_inv[0], seg_inv[1])
    if seg_rad is not None:
        r0, r1, beta_b = seg_rad

        def xi_radial(r):
            return (r - r0) * jnp.cos(beta_b)

        def on_radial(r):
            h = r * jnp.sin(beta_b)
            return densities(xi_radial(r), h) * jnp.cos(beta_b)

        parts = parts + segment(on_radial, xi_radial, r0, r1, r0, r1)
    if generated:

        def axis_and_half(u):
            radius, beta = cut.at(u)
            return radius * jnp.cos(beta), radius * jnp.sin(beta)

        def xi_fillet(t):
            x = axis_and_half(t)[0]
            return (x_root - x) if gear.internal else (x - x_root)

        def on_fillet(t):
            # In the fraction t of the fillet (0 at the root): the roll angle runs either way.
            (x, h), (dx, _) = jax.jvp(axis_and_half, (t,), (jnp.ones_like(t),))
            xi = (x_root - x) if gear.internal else (x - x_root)
            return densities(xi, h) * jnp.abs(dx)

        parts = parts + segment(on_fillet, xi_fillet, t_deep, 1.0, t_deep, 1.0)

    if gear.internal and model.ring_root == "rim":
        # The rim held at its outer radius under the root section's stresses (rim.py); u_f from the
        # root circle to where the force's line meets the tooth axis, towards the tip.
        u_f = rf - xc_abs - hc * jnp.tan(alpha1)
        coefficients = rim_root_compliances(gear.rim_radius / rf, theta_root, model.kolosov(gear, material))
        foundation = rim_root_compliance(coefficients, alpha1, u_f / rf, g, b)
    elif gear.internal:
        foundation = jnp.zeros_like(parts[0])
    else:
        theta_f = theta_root
        h_f = rf / gear.rim_radius
        u_f = xc_abs - hc * jnp.tan(alpha1) - rf
        s_f = 2.0 * rf * theta_f
        lam = u_f / s_f
        lstar, mstar, pstar, qstar = (sainsot_coefficient(n, theta_f, h_f) for n in "LMPQ")
        # The plane's modulus as in the beam terms (E' in plane strain; Sainsot's fit freezes nu).
        foundation = (
            ca**2 / (e * b) * (lstar * lam**2 + mstar * lam + pstar * (1 + qstar * jnp.tan(alpha1) ** 2))
        )

    return {"bending": parts[0], "shear": parts[1], "axial": parts[2], "foundation": foundation}
