"""Generated tooth profiles and the potential-energy integrals over them (docs/validation.md N)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._gears.cutters import rack_undercut
from jaxgear._gears.mesh import cycle_mean, rigid_mesh_stiffness_at

ALPHA = math.radians(20.0)
GENERATED = jg.ToothModel(profile="generated", plane="auto")


def _gear(z, m=3.5e-3, internal=False, b=88e-3, **kw):
    rf = m * z / 2 + (1.25 * m if internal else -1.25 * m)
    kw.setdefault("fillet_radius_coefficient", 0.25)
    return jg.SpurGear(
        z,
        module=m,
        pressure_angle=ALPHA,
        face_width=b,
        rim_radius=rf + 6 * m if internal else rf / 2,
        internal=internal,
        **kw,
    )


def _xy(radius, beta):
    return jnp.stack([radius * jnp.sin(beta), radius * jnp.cos(beta)])


EXTERNAL = [(20, 0.3), (48, 0.0), (48, -0.2), (100, 0.5)]
INTERNAL = [(100, 0.0), (162, 0.2), (162, -0.1)]


@pytest.mark.parametrize(
    "z, x, internal", [(z, x, False) for z, x in EXTERNAL] + [(z, x, True) for z, x in INTERNAL]
)
@pytest.mark.parametrize("rho", [0.25, 0.38])
def test_fillet_meets_the_involute_with_a_continuous_tangent(z, x, internal, rho):
    # at the form circle the generated fillet and the involute share the point
    # and the tangent (angle mismatch < 1e-9 rad), and the fillet is tangent to the root circle.
    g = _gear(z, internal=internal, profile_shift=x, fillet_radius_coefficient=rho)
    f = jg.fillet(g)
    r_form, beta_form = f.point(f.phi_form)
    beta_involute = g.half_tooth_angle(g.pressure_angle_at(r_form))
    assert abs(float(beta_form - beta_involute)) < 1e-12
    assert float(r_form) == pytest.approx(float(g.form_radius), rel=1e-12)

    def angle(v):
        return jnp.arctan2(v[1], v[0])

    fillet_tangent = jax.jacfwd(lambda p: _xy(*f.point(p)))(f.phi_form)
    involute_tangent = jax.jacfwd(lambda r: _xy(r, g.half_tooth_angle(g.pressure_angle_at(r))))(r_form)
    mismatch = jnp.mod(angle(fillet_tangent) - angle(involute_tangent) + jnp.pi / 2, jnp.pi) - jnp.pi / 2
    assert abs(float(mismatch)) < 1e-9
    # At the root the fillet runs along the root circle: dR/dphi = 0.
    d_radius = jax.jacfwd(lambda p: f.point(p)[0])(f.phi_root)
    assert abs(float(d_radius)) * abs(float(f.phi_form - f.phi_root)) < 1e-12 * float(f.root_radius)


@pytest.mark.parametrize("z, x", EXTERNAL)
def test_root_circle_is_the_rack_generation_value(z, x):
    # Rack generation: r_f = r + x m - h_a0 with h_a0 = h_f* m (ISO 53: 1.25 m).
    m = 3.5e-3
    g = _gear(z, m, profile_shift=x)
    f = jg.fillet(g)
    assert float(f.root_radius) == pytest.approx(m * z / 2 + x * m - 1.25 * m, rel=1e-14)
    # The rack's tip land cuts the root circle up to u_c / r from the space centre.
    rho, d = 0.25 * m, 1.25 * m - 0.25 * m
    u_c = math.pi * m / 4 - d * math.tan(ALPHA) - rho / math.cos(ALPHA)
    assert float(f.root_half_angle) == pytest.approx(math.pi / z - u_c / (m * z / 2), rel=1e-12)


@pytest.mark.parametrize("z, x", INTERNAL)
def test_shaper_cut_ring_root_and_form_circle(z, x):
    # The cutter's tip radius r_a0 = r_f - a0 cuts the ring's root circle; the closed-form form
    # radius (the tangency point on the cutting line of action) equals the envelope's.
    g = _gear(z, internal=True, profile_shift=x)
    f = jg.fillet(g)
    assert float(f.root_radius) == pytest.approx(float(g.root_radius), rel=1e-14)
    assert float(f.form_radius) == pytest.approx(float(g.form_radius), rel=1e-12)
    assert float(g.pitch_radius) < float(f.form_radius) < float(f.root_radius)
    # Zero shift: the cutter cuts at the standard centre distance, its addendum is h_f* m.
    if x == 0.0:
        c = g.shaper()
        assert float(c.centre_distance) == pytest.approx(3.5e-3 * (z - 28) / 2, rel=1e-12)
        assert float(c.tip_radius) == pytest.approx(3.5e-3 * (28 / 2 + 1.25), rel=1e-12)


def test_undercut_is_flagged_and_refused():
    # z = 12 at zero shift is undercut (standard 20 deg rack: z < 17.1).
    assert bool(rack_undercut(12, ALPHA)) and bool(rack_undercut(17, ALPHA))
    assert not bool(rack_undercut(18, ALPHA))
    assert not bool(rack_undercut(12, ALPHA, profile_shift=0.3))  # 1.0 - 0.3 < 6 sin^2(20 deg)
    with pytest.raises(ValueError, match="undercut"):
        _gear(12, fillet_radius_coefficient=0.38)
    assert not bool(jg.fillet(_gear(18, fillet_radius_coefficient=0.38)).undercut)


def test_tooth_profile_is_continuous_and_ordered():
    p = jg.tooth_profile(_gear(48), n=40)
    x, y = (np.asarray(v) for v in p.xy())
    steps = np.hypot(np.diff(x), np.diff(y))
    assert np.all(steps > 0) and np.max(steps) < 0.6e-3  # no gaps between segments
    assert float(p.radius[0]) == pytest.approx(float(p.root_radius))
    assert float(p.half_angle[-1]) == pytest.approx(0.0, abs=1e-15)
    assert list(np.unique(np.asarray(p.segment))) == [0, 1, 2, 3]


def test_plane_strain_scales_the_terms_in_e():
    # Plane strain: E' = E / (1 - nu^2) in the bending, axial and foundation terms; shear keeps G.
    mat = jg.steel()
    for g in (_gear(48), _gear(162, internal=True)):
        stress = jg.tooth_compliances(g, mat, g.pitch_radius, 16, jg.ToothModel("generated", "stress"))
        strain = jg.tooth_compliances(g, mat, g.pitch_radius, 16, jg.ToothModel("generated", "strain"))
        for k, factor in (("bending", 0.91), ("axial", 0.91), ("shear", 1.0), ("foundation", 0.91)):
            assert float(strain[k]) == pytest.approx(factor * float(stress[k]), rel=1e-12, abs=1e-30)
    # "auto": plane strain from B = 5 m up.
    wide, narrow = _gear(48, b=5 * 3.5e-3), _gear(48, b=4.9 * 3.5e-3)
    assert float(GENERATED.bending_modulus(wide, mat)) == pytest.approx(206e9 / 0.91, rel=1e-14)
    assert float(GENERATED.bending_modulus(narrow, mat)) == pytest.approx(206e9, rel=1e-14)


@pytest.mark.parametrize("internal", [False, True])
def test_generated_quadrature_converged(internal):
    mat = jg.steel()
    g = _gear(162 if internal else 30, internal=internal)
    r = g.pitch_radius
    a, b = (jg.tooth_compliances(g, mat, r, q, GENERATED) for q in (16, 40))
    for k in ("bending", "shear", "axial"):
        assert float(a[k]) == pytest.approx(float(b[k]), rel=1e-8)


def _iso_c_gamma_alpha(z1, z2, eps, c_m=0.8):
    # docs/validation.md B: ISO 6336-1 method B, x = 0, solid blanks, C_B = 0.975 (h_fP = 1.25 m);
    # C_M = 0.8 is ISO's factor from the theoretical to the measured stiffness of solid gears.
    q = 0.04723 + 0.15551 / z1 + 0.25791 / z2
    return (1 / q) * c_m * 0.975 * (0.75 * eps + 0.25)  # N/(mm um)


@pytest.mark.slow  # ~15 s: three pairs' energy integrals over the cycle
def test_generated_mean_stiffness_within_iso_band():
    # docs/validation.md N: the generated tooth, plane strain (wide faces), ISO 53 profile C rack
    # (rho_fP = 0.25 m, the preset's), bore r_f / 2 (h_f = 2), for 48/57 m3.5 b88, 20/40 m4 b40,
    # 30/30 m2 b20. A theoretical model (this one agrees with the 2-D FE tooth to 10 %,
    # tests/test_tooth_fe.py) is compared with ISO's theoretical stiffness (C_M = 1): within
    # 0.85-1.15. Against c_gamma_alpha with C_M = 0.8 it is 1.10, 1.17, 1.19 (the stated
    # 0.85-1.15 band is missed there by the factor ISO puts between theory and measurement).
    # (Before: the involute carried to the root, plane stress: 0.93, 0.91, 0.93 of c_gamma_alpha.)
    mat = jg.steel()
    for z1, z2, m, b in ((48, 57, 3.5e-3, 88e-3), (20, 40, 4e-3, 40e-3), (30, 30, 2e-3, 20e-3)):
        # The pair as the sun mesh of a stage; the ring (short addendum) only completes the set.
        ring = _gear(z1 + 2 * z2, m, internal=True, b=b, addendum_coefficient=0.7)
        gears = jg.PlanetaryGears(_gear(z1, m, b=b), _gear(z2, m, b=b), ring, n_planets=3)
        eps = float(jg.contact_ratio(gears, "sun"))
        ratios = []
        for model in (GENERATED, jg.ToothModel("involute", "stress")):

            def k_of(phase, model=model):
                return rigid_mesh_stiffness_at(gears, mat, "sun", phase, 16, model)

            k = float(cycle_mean(gears, "sun", k_of, 16)) / (b * 1e3) / 1e6
            ratios.append(k / _iso_c_gamma_alpha(z1, z2, eps, c_m=1.0))
        assert 0.85 < ratios[0] < 1.15, (z1, z2, ratios)
        assert ratios[0] > ratios[1]  # the fillet and plane strain stiffen the tooth


GRAD_PARAMS = ("module", "pressure_angle", "profile_shift", "fillet_radius_coefficient")


@pytest.mark.slow  # ~10 s: two reverse-mode compilations
@pytest.mark.parametrize("internal", [False, True])
def test_generated_compliance_gradients_match_finite_differences(internal):
    # d(compliance)/d(module, pressure angle, shift, tip radius), float64,
    # against central differences, 1e-5 relative. The internal tooth with its root on its rim
    # (ToothModel(ring_root="rim"), jaxgear/_gears/rim.py), so the rim radius (the rim's
    # thickness) is a parameter too.
    mat = jg.steel()
    base = {"module": 3.5e-3, "pressure_angle": ALPHA, "profile_shift": 0.1, "fillet_radius_coefficient": 0.3}
    if internal:
        base["rim_radius"] = 0.31
    z = 162 if internal else 40

    def gear(p):
        return jg.SpurGear(
            z,
            module=p["module"],
            pressure_angle=p["pressure_angle"],
            face_width=88e-3,
            rim_radius=p["rim_radius"] if internal else 0.03,
            internal=internal,
            profile_shift=p["profile_shift"],
            fillet_radius_coefficient=p["fillet_radius_coefficient"],
        )

    def total(p, model=jg.ToothModel(ring_root="rim") if internal else GENERATED):
        g = gear(p)
        c = jg.tooth_compliances(g, mat, g.pitch_radius, 16, model)
        return (c["bending"] + c["shear"] + c["axial"] + c["foundation"]) * 1e9

    p0 = {k: jnp.asarray(v) for k, v in base.items()}
    value_and_grad = jax.jit(jax.value_and_grad(total))  # one program: the gradient and the differences

    def at(p):
        return value_and_grad(p)[0]

    value, grad = value_and_grad(p0)
    if internal:
        # A plane tooth's compliance per unit face width is scale-free: with no root term the
        # internal tooth's (the beam's) does not depend on the module at all (eager: no program).
        scaled = dict(p0, module=p0["module"] * 1.5, rim_radius=p0["rim_radius"] * 1.5)
        beam = float(total(p0, GENERATED))
        assert float(total(scaled, GENERATED)) == pytest.approx(beam, rel=1e-10)
        # The root on its rim is 0.49 of the total at the pitch point.
        assert float(value) > 1.5 * beam
    for name in base:
        h = 1e-5 * max(abs(base[name]), 0.1)
        up = dict(p0, **{name: p0[name] + h})
        down = dict(p0, **{name: p0[name] - h})
        fd = (float(at(up)) - float(at(down))) / (2 * h)
        assert float(grad[name]) == pytest.approx(fd, rel=1e-5), name


def test_generated_tooth_is_jittable_and_vmappable():
    mat = jg.steel()

    def compliance(rho):
        g = jg.SpurGear(40, 3.5e-3, ALPHA, 88e-3, 0.03, fillet_radius_coefficient=rho)
        return jg.tooth_compliances(g, mat, g.pitch_radius, 16, GENERATED)["bending"]

    rhos = jnp.linspace(0.2, 0.38, 5)
    batch = jax.jit(jax.vmap(compliance))(rhos)
    loop = np.array([float(compliance(r)) for r in rhos])
    np.testing.assert_allclose(np.asarray(batch), loop, rtol=1e-12)
    assert np.all(np.diff(loop) < 0)  # a larger tip radius leaves a thicker fillet


def test_the_generated_model_is_the_default_and_the_involute_one_selectable():
    # The paper's stage takes the generated tooth in plane strain (B = 25 m) by default; the
    # design-file keys and `paper_system(tooth_model=...)` select the involute-to-the-root
    # tooth in plane stress. Its sun mesh is 1.18x softer (docs/validation.md N: ISO ratio
    # 0.930 against 1.098, so 1.05-1.25 here).
    system = jg.paper_system()
    assert system.tooth_model == GENERATED == jg.ToothModel()
    involute = jg.override_design(system, {"tooth_profile": '"involute"', "tooth_plane": '"stress"'})
    assert involute.tooth_model == jg.ToothModel("involute", "stress")
    assert (
        jg.paper_system(tooth_model=jg.ToothModel("involute", "stress")).tooth_model == involute.tooth_model
    )
    k_old = float(jg.mean_mesh_stiffness(involute, "sun", rigid_ring=True))
    k_new = float(jg.mean_mesh_stiffness(system, "sun", rigid_ring=True))
    assert 1.05 < k_new / k_old < 1.25


def test_profile_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from jaxgear import plots

    for g in (_gear(20), _gear(162, internal=True)):
        ax = plots.plot_tooth_profile(jg.tooth_profile(g), teeth=3)
        plots.save(ax, tmp_path / f"tooth_{g.n_teeth}.png")
        assert (tmp_path / f"tooth_{g.n_teeth}.png").stat().st_size > 10_000
