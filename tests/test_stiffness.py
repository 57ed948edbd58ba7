"""Potential-energy tooth stiffness (docs/validation.md B, C, E)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._gears.tooth import hertz_compliance, sainsot_coefficient

from helpers import paper_ring_system

# The paper's sources' tooth (involute to the root circle, plane stress): the rack-limit and
# radial-flank tests below check its segments. The default generated tooth cuts the ring with a
# pinion-type cutter, whose fillet does not tend to the rack's as z grows.
INVOLUTE = jg.ToothModel("involute", "stress")

M, ALPHA, B = 3.5e-3, math.radians(20.0), 88e-3

# docs/validation.md C (Sainsot, Velex & Duverger 2004), typed again here from the table.
TABLE_C = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}


@pytest.mark.parametrize("theta_f, h_f", [(0.1, 1.5), (0.2, 2.0), (0.35, 3.0), (0.05, 6.0)])
def test_sainsot_polynomials_match_table(theta_f, h_f):
    for name, (a, b, c, d, e, f) in TABLE_C.items():
        expected = a / theta_f**2 + b * h_f**2 + c * h_f / theta_f + d / theta_f + e * h_f + f
        assert float(sainsot_coefficient(name, theta_f, h_f)) == pytest.approx(expected, rel=1e-13)


def test_hertz_closed_form(paper):
    e, nu, b = 206e9, 0.3, 88e-3
    assert float(1 / hertz_compliance(paper.material, b)) == pytest.approx(
        math.pi * e * b / (4 * (1 - nu**2)), rel=1e-13
    )


@pytest.mark.slow  # ~20 s: the energy integrals at three quadrature orders
def test_quadrature_converged(paper):
    # Doubling the Gauss-Legendre order changes the cycle mean by < 1e-6 (relative).
    fine = paper_ring_system(quadrature_order=32)
    for mesh in ("sun", "ring"):
        k16 = float(jg.mean_mesh_stiffness(paper, mesh, rigid_ring=True))
        k32 = float(jg.mean_mesh_stiffness(fine, mesh, rigid_ring=True))
        assert abs(k16 / k32 - 1) < 1e-6


def test_linear_in_face_width():
    # docs/validation.md E: every energy-method term scales as 1/B.
    phase = jnp.linspace(0.0, 0.99, 37)
    for mesh in ("sun", "ring"):
        # Compiled once per mesh (the face width is a leaf): op by op this took 10 s.
        k = jax.jit(
            lambda b: jg.mesh_stiffness_at(paper_ring_system(face_width=b), mesh, phase, rigid_ring=True)
        )
        k1, k2 = k(0.05), k(0.15)
        np.testing.assert_allclose(np.asarray(k2), 3.0 * np.asarray(k1), rtol=1e-12)


def _iso_c_gamma_alpha(z1, z2, eps):
    # docs/validation.md B: ISO 6336-1 method B, x = 0, solid blanks, standard rack.
    q = 0.04723 + 0.15551 / z1 + (0.25791 / z2 if z2 else 0.0)
    c_prime = (1 / q) * 0.8 * 1.0 * 0.975
    return c_prime * (0.75 * eps + 0.25)  # N/(mm um)


def test_mean_stiffness_in_iso_band(paper):
    # Band: within a factor 1.5 of ISO c_gamma_alpha (docs/validation.md B). The energy
    # method differs from ISO's fitted formula by its foundation model; for the
    # ring (z_n2 -> infinity in ISO for internal gears) our rigid rim makes it stiffer.
    width_mm = 88.0
    eps_s = float(jg.contact_ratio(paper.gears, "sun"))
    eps_r = float(jg.contact_ratio(paper.gears, "ring"))
    for mesh, iso in (
        ("sun", _iso_c_gamma_alpha(48, 57, eps_s)),
        ("ring", _iso_c_gamma_alpha(57, None, eps_r)),
    ):
        ours = float(jg.mean_mesh_stiffness(paper, mesh, rigid_ring=True)) / width_mm / 1e6  # N/(mm um)
        assert 1 / 1.5 < ours / iso < 1.5, (mesh, ours, iso)


def test_double_contact_fraction(paper):
    n = 4000
    for mesh in ("sun", "ring"):
        res = jg.mesh_stiffness(paper, mesh, n=n, rigid_ring=True)
        frac = float(jnp.mean(res.pairs_in_contact == 2))
        assert abs(frac - (float(res.contact_ratio) - 1)) <= 1.0 / n
        assert set(np.unique(np.asarray(res.pairs_in_contact))) == {1, 2}
        # Jumps exactly where geometry puts them: stiffness steps up at phase 0
        # (pair enters) and down at eps - 1 (pair leaves).
        f = float(jg.mesh_geometry(paper.gears, mesh).double_contact_fraction)
        assert f == pytest.approx(float(res.jump_phases[1]), abs=1e-14)

        # The probes read the jump phase in the same (compiled) evaluation as the
        # stiffness: jit and eager may differ in the last bits of eps.
        @jax.jit
        def at(offset):
            jump = jg.mesh_geometry(paper.gears, mesh).double_contact_fraction
            return jg.mesh_stiffness_at(paper, mesh, jump + offset, rigid_ring=True)

        below, above = at(-1e-9), at(0.0)
        assert float(below) > 1.3 * float(above)


def test_single_pair_stiffness_is_smooth(paper):
    # The single-pair stiffness along the path has no jumps: second differences small.
    geo = jg.mesh_geometry(paper.gears, "sun")
    s = jnp.linspace(0.0, float(geo.length), 201)
    k = jax.vmap(lambda x: jg.pair_stiffness(paper.gears, paper.material, "sun", x))(s)
    d2 = np.diff(np.asarray(k), 2)
    assert np.max(np.abs(d2)) < 1e-3 * float(jnp.max(k))


def test_internal_and_external_teeth_meet_in_the_rack_limit():
    mat = jg.steel()
    gaps = []
    for z in (200, 800, 3200):
        r = M * z / 2
        ext = jg.SpurGear(z, module=M, pressure_angle=ALPHA, face_width=B, rim_radius=r - 10 * M)
        itn = jg.SpurGear(
            z, module=M, pressure_angle=ALPHA, face_width=B, rim_radius=r + 10 * M, internal=True
        )
        # Load at the same height above the root: external pitch circle, internal pitch circle.
        ce = jg.tooth_compliances(ext, mat, ext.pitch_radius, model=INVOLUTE)
        ci = jg.tooth_compliances(itn, mat, itn.pitch_radius, model=INVOLUTE)
        te = float(ce["bending"] + ce["shear"] + ce["axial"])
        ti = float(ci["bending"] + ci["shear"] + ci["axial"])
        gaps.append(abs(te / ti - 1))
    # First-order convergence to the rack: the gap shrinks ~4x when z grows 4x.
    assert 3.0 < gaps[0] / gaps[1] < 5.0
    assert 3.0 < gaps[1] / gaps[2] < 5.0
    assert gaps[2] < 5e-3


def test_root_below_base_circle_includes_radial_flank():
    # z = 30 < 42: root circle below the base circle; the radial segment adds compliance.
    mat = jg.steel()
    g = jg.SpurGear(30, module=M, pressure_angle=ALPHA, face_width=B, rim_radius=0.02)
    assert float(g.root_radius) < float(g.base_radius)
    c = jg.tooth_compliances(g, mat, g.pitch_radius, model=INVOLUTE)
    c_more = jg.tooth_compliances(g, mat, g.pitch_radius, order=40, model=INVOLUTE)
    for k in ("bending", "shear", "axial"):
        assert float(c[k]) > 0
        assert float(c[k]) == pytest.approx(float(c_more[k]), rel=1e-6)


SUN_DESIGN = {"module": 3.5e-3, "face_width": 88e-3, "pressure_angle": math.radians(20.0)}


@pytest.fixture(scope="module")
def sun_mean_and_gradient():
    # The sun mesh's mean stiffness and its gradient in the module, face width and pressure
    # angle: one compiled program (one reverse pass gives all three; eager, jax.grad would
    # compile the tables' JVP and its transpose as programs of their own), shared below.
    def f(design):
        return jg.mean_mesh_stiffness(paper_ring_system(**design), "sun")

    program = jax.jit(jax.value_and_grad(f))
    return lambda **changes: program({k: jnp.asarray(changes.get(k, v)) for k, v in SUN_DESIGN.items()})


@pytest.mark.slow  # ~25 s: the mean stiffness's gradient program through the generated tooth
@pytest.mark.parametrize("name", ["face_width", "pressure_angle"])
def test_grad_of_sun_mean_stiffness_matches_finite_difference(sun_mean_and_gradient, name):
    x0 = SUN_DESIGN[name]
    g = float(sun_mean_and_gradient()[1][name])
    h = 1e-4 * x0  # truncation ~1e-8
    up, down = (float(sun_mean_and_gradient(**{name: x0 + d})[0]) for d in (h, -h))
    assert g == pytest.approx((up - down) / (2 * h), rel=1e-6)


@pytest.mark.slow  # the gradient program of the test above
def test_tooth_stiffness_gradient_in_the_module_is_zero(sun_mean_and_gradient):
    # The size invariance below as a derivative: d ln k / d ln m = 0.
    k, grads = sun_mean_and_gradient()
    assert abs(float(grads["module"]) * SUN_DESIGN["module"] / float(k)) < 1e-9


@pytest.mark.extended  # ~50 s each
@pytest.mark.parametrize("name", ["module", "pressure_angle"])
def test_grad_of_ring_mean_stiffness_matches_finite_difference(name):
    # The ring mesh for the module: with the bores scaled, the teeth alone are size-invariant
    # (see the next test); the ring's rim and sleeve are not.
    x0 = SUN_DESIGN[name]

    def f(x):
        return jg.mean_mesh_stiffness(paper_ring_system(**{name: x}), "ring", bolt_angle=0.05)

    value_and_grad = jax.jit(jax.value_and_grad(f))
    g = float(value_and_grad(jnp.asarray(x0))[1])
    # Step 1e-4: truncation ~1e-8; smaller steps meet round-off of the bolted-ring
    # solve in the flexible ring mesh.
    h = 1e-4 * x0
    fd = (float(value_and_grad(x0 + h)[0]) - float(value_and_grad(x0 - h)[0])) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-6)


def test_tooth_stiffness_is_size_invariant():
    # k/B depends on the tooth shape only: scaling the module (bores scale with it in the
    # preset) leaves the sun mesh unchanged, to rounding, over a factor of 2.3 in size.
    f = jax.jit(lambda m: jg.mean_mesh_stiffness(paper_ring_system(module=m), "sun"))
    k = [float(f(jnp.asarray(m))) for m in (2.5e-3, SUN_DESIGN["module"], 5.75e-3)]
    assert k[0] == pytest.approx(k[1], rel=1e-12) and k[2] == pytest.approx(k[1], rel=1e-12)


def test_vmap_over_face_widths_equals_loop():
    widths = jnp.linspace(0.04, 0.12, 8)
    f = jax.jit(lambda b: jg.mean_mesh_stiffness(paper_ring_system(face_width=b), "sun"))
    batched = jax.vmap(f)(widths)
    looped = jnp.stack([f(b) for b in widths])
    np.testing.assert_allclose(np.asarray(batched), np.asarray(looped), rtol=1e-13)


@pytest.mark.parametrize(
    "overrides, mesh",
    [
        ({}, "sun"),
        ({}, "ring"),
        pytest.param({"pressure_angle": math.radians(22.5), "module": 5e-3}, "ring", marks=pytest.mark.slow),
        pytest.param({"tooth_model": INVOLUTE}, "sun", marks=pytest.mark.slow),
    ],
    ids=["paper-sun", "paper-ring", "22.5deg-m5-ring", "involute-sun"],
)  # ~4 s each: the tables and the direct evaluation compile the energy-method integrals
def test_pair_table_reproduces_the_energy_method(overrides, mesh):
    # The dynamics, the stiffness over the cycle and its means read one pair's stiffness from
    # its degree-24 Chebyshev interpolant (jaxgear/_gears/pair_table.py); the direct
    # energy-method evaluation (mesh_stiffness_at) must agree to 1e-12 over the cycle.
    system = jg.paper_system(**overrides)
    n = 400
    phase = jnp.arange(n) / n
    table = jg.mesh_stiffness(system, mesh, n=n, rigid_ring=True)
    direct = jax.jit(lambda s: jg.mesh_stiffness_at(s, mesh, phase, rigid_ring=True))(system)
    np.testing.assert_allclose(np.asarray(table.stiffness), np.asarray(direct), rtol=1e-12)


def test_stiffness_tables_are_computed_outside_every_callers_program(monkeypatch):
    # The pair tables are their own compiled programs (jaxgear/_system/stiffness.py): every
    # eager caller -- the stiffness over the cycle, its mean, the compliance budget, the lumped
    # stage, the sleeve study, the periodic and transient solves -- asks the shared program for
    # them with concrete inputs; none traces the energy-method integrals into its own program.
    import jaxgear._system.stiffness as stiffness

    shared, calls = stiffness._pair_table, []

    def spy(gears, *args):
        calls.append(all(not isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(gears)))
        return shared(gears, *args)

    monkeypatch.setattr(stiffness, "_pair_table", spy)
    paper = paper_ring_system()  # the paper's ring model: a cheaper ring solve to compile
    callers = {
        "mesh_stiffness": lambda: jg.mesh_stiffness(paper, "ring", n=64, rigid_ring=True),
        "mean_mesh_stiffness": lambda: jg.mean_mesh_stiffness(paper, "sun"),
        "compliance_budget": lambda: jg.compliance_budget(paper),
        "lumped_stage": lambda: jg.lumped_stage(paper),
        "sleeve_study": lambda: jg.sleeve_study(paper, thicknesses=(6e-3, 9e-3), n=32),
        "stiffness_tables": lambda: stiffness.stiffness_tables(paper, rigid_ring=True),
    }
    for name, call in callers.items():
        calls.clear()
        call()
        assert calls and all(calls), (name, calls)
