"""Property tests over random valid designs (hypothesis): what must hold for every stage, not one.

The strategy draws the paper's stage with its continuous values moved over wide ranges
(module, pressure angle, face width, sleeve thickness, masses, bearing stiffness, damping,
speed, torque) and 3 or 5 planets; a draw the stage's own checks reject (interference, a
contact ratio below 1) is discarded. Tooth counts stay the paper's, so every draw reuses the
same compiled programs and the file stays within the default suite's budget.
"""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import jaxgear as jg
from jaxgear._dynamics.matrices import stage_matrices
from jaxgear._dynamics.model import PlanetaryModel
from jaxgear._dynamics.runge_kutta import StagedTsit5

# This suite's runtime type checker (beartype) samples container items with `random`, which
# hypothesis reports as a strategy using the random module: not ours, and harmless here.
pytestmark = pytest.mark.filterwarnings("ignore::hypothesis.errors.HypothesisDeprecationWarning")

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def designs(draw):
    overrides = dict(
        ring_model="paper",  # the properties do not depend on the ring model; this one is cheaper
        n_planets=draw(st.sampled_from([3, 5])),
        module=draw(st.floats(2.5e-3, 5e-3)),
        pressure_angle=math.radians(draw(st.floats(19.0, 22.0))),
        face_width=draw(st.floats(40e-3, 120e-3)),
        sleeve_thickness=draw(st.floats(3e-3, 18e-3)),
        planet_bearing_stiffness=draw(st.floats(1e7, 1e9)),
        mesh_damping_ratio=draw(st.floats(0.0, 0.2)),
        input_speed=draw(st.floats(20.0, 400.0)),
        input_torque=draw(st.floats(100.0, 5000.0)),
    )
    try:
        system = jg.paper_system(**overrides)
    except ValueError:
        assume(False)
    scale = draw(st.floats(0.5, 2.0))
    return eqx.tree_at(
        lambda s: (s.dynamics.sun.mass, s.dynamics.planet.mass, s.dynamics.carrier.mass),
        system,
        (
            system.dynamics.sun.mass * scale,
            system.dynamics.planet.mass * scale,
            system.dynamics.carrier.mass * scale,
        ),
    )


def _contact_ratio_closed_form(system, mesh):
    # Textbook involute formula for standard (unshifted, h_a* = 1) gears, written out independently.
    g = system.gears
    m, a0 = float(g.sun.module), float(g.sun.pressure_angle)
    zs, zp, zr = g.sun.n_teeth, g.planet.n_teeth, g.ring.n_teeth
    pb = math.pi * m * math.cos(a0)

    def tangent(z, tip):
        r = m * z / 2
        return math.sqrt(tip**2 - (r * math.cos(a0)) ** 2)

    if mesh == "sun":
        a = m * (zs + zp) / 2
        return (tangent(zs, m * zs / 2 + m) + tangent(zp, m * zp / 2 + m) - a * math.sin(a0)) / pb
    a = m * (zr - zp) / 2
    return (tangent(zp, m * zp / 2 + m) - tangent(zr, m * zr / 2 - m) + a * math.sin(a0)) / pb


@SETTINGS
@given(designs())
def test_mass_and_stiffness_matrices_are_symmetric_and_definite(system):
    m, k = (np.asarray(a) for a in stage_matrices(jg.lumped_stage(system)))
    n = 3 * (system.n_planets + 3) - 1  # the ring's rotation is held (bolted)
    assert m.shape == (n,) and np.all(m > 0)  # M diagonal, positive definite
    assert np.allclose(k, k.T, rtol=0, atol=1e-12 * np.abs(k).max())
    eig = np.linalg.eigvalsh(k)
    # Every member on a support or held: no rigid-body mode, K positive definite.
    assert eig.min() > 1e-9 * eig.max()


@SETTINGS
@given(designs())
def test_contact_ratios_equal_the_closed_form(system):
    for mesh in ("sun", "ring"):
        eps = float(jg.contact_ratio(system.gears, mesh))
        assert 1.0 <= eps < 3.0
        assert abs(eps - _contact_ratio_closed_form(system, mesh)) < 1e-12


@SETTINGS
@given(designs())
def test_mesh_stiffness_is_positive_and_finite(system):
    for mesh, kw in (("sun", {}), ("ring", {"rigid_ring": True})):
        res = jg.mesh_stiffness(system, mesh, n=64, **kw)
        k = np.asarray(res.stiffness)
        assert np.all(np.isfinite(k)) and k.min() > 0
        # Between the single- and the double-pair stiffness: the cycle mean lies inside [min, max].
        assert float(res.minimum) <= float(res.mean) <= float(res.maximum)


@SETTINGS
@given(designs())
def test_every_mode_has_a_lin_parker_kind(system):
    # Lin & Parker (1999): with equally spaced identical planets every mode is rotational,
    # translational (degenerate pairs) or, for N > 3, a planet mode (docs/validation.md A).
    modes = jg.modes(system)
    f = np.asarray(modes.frequencies)
    assert np.all(np.isfinite(f)) and f.min() > 0 and np.all(np.diff(f) >= 0)
    assert "mixed" not in modes.kinds
    assert modes.kinds.count("rotational") == 5  # six central-member rotations, the ring's held
    assert modes.kinds.count("planet") == 3 * (system.n_planets - 3)


class _Constant(eqx.Module):
    # A mesh stiffness that does not vary over the cycle (nondimensional).
    k: jax.Array

    def __call__(self, phase):
        return jnp.broadcast_to(self.k, jnp.shape(phase))


@eqx.filter_jit
def _energy_check(system, x0, v0, omega_h):
    # The stage's own vector field, undamped, unforced and with constant mesh stiffness (each
    # mesh frozen at one phase, the ring rigid, every error and the load removed): its energy
    # E = v'Mv/2 + x'Kx/2 (K with the carrier-frame centripetal term; the gyroscopic term is
    # skew and does no work). Returns (dE/dt / its two terms' size at (x0, v0), the relative
    # drift of E over 400 steps of StagedTsit5 at omega_max * h = omega_h, omega_max).
    m = PlanetaryModel(system, rigid_ring=True)
    k_s, k_r = m.sun_table(jnp.asarray(0.3)), m.ring_table(jnp.asarray(0.7))
    removed = (m.f_const, m.sun_error, m.ring_error, m.static_sun, m.static_ring, m.ecc, m.planet_ecc)
    m = eqx.tree_at(
        lambda m: (
            (m.sun_table, m.ring_table, m.f_const, m.sun_error, m.ring_error)
            + (m.static_sun, m.static_ring, m.ecc, m.planet_ecc, m.ring_ecc)
        ),
        m,
        (_Constant(k_s), _Constant(k_r), *(jnp.zeros_like(a) for a in removed), jnp.zeros_like(m.ring_ecc)),
    )
    n = m.layout.size
    k = m.k_lin + k_s * m.b_sun.T @ m.b_sun + k_r * m.b_ring.T @ m.b_ring
    omega = jnp.sqrt(jnp.max(jnp.linalg.eigvalsh(k / jnp.sqrt(jnp.outer(m.mass, m.mass)))))

    def energy(y):
        return 0.5 * y[n:] @ (m.mass * y[n:]) + 0.5 * y[:n] @ k @ y[:n]

    y0 = jnp.concatenate([x0, v0])
    acc = m.vector_field(0.0, y0)[n:]
    inertia, spring = v0 @ (m.mass * acc), v0 @ k @ x0
    ts = jnp.arange(401) * (omega_h / omega)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(m.vector_field),
        StagedTsit5(),
        ts[0],
        ts[-1],
        None,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.StepTo(ts),
        max_steps=400,
    )
    e = jax.vmap(energy)(sol.ys)
    return (inertia + spring) / (jnp.abs(inertia) + jnp.abs(spring)), jnp.max(jnp.abs(e - e[0])) / e[0], omega


@pytest.mark.slow  # ~18 s on CI: each random planet count compiles its own energy check
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(designs(), st.integers(0, 2**32 - 1))
def test_undamped_unforced_constant_stiffness_energy_is_conserved(system, seed):
    # From a random state: the field conserves energy exactly (dE/dt = 0 to rounding), and the
    # solver conserves it to its order: over 400 steps at omega_max h = 0.1 the relative
    # drift is below 1e-7 (measured 1.3e-8 to 2.2e-8 on three stages), and doubling h raises
    # it by at least 2^4 (Tsit5 is 5th order; measured 55-57x).
    system = jg.replace(system, mesh_damping_ratio=0.0, support_damping_ratio=0.0)
    rng = np.random.default_rng(seed)
    n = 3 * (system.n_planets + 3) - 1  # the ring's rotation is held
    x0, v0 = jnp.asarray(rng.normal(size=n)), jnp.asarray(rng.normal(size=n))
    rate, fine, omega = _energy_check(system, x0, v0, jnp.asarray(0.1))
    _, coarse, _ = _energy_check(system, x0, v0, jnp.asarray(0.2))
    assert abs(float(rate)) < 1e-12
    assert float(fine) < 1e-7, (float(fine), float(omega))
    assert float(coarse) > 16 * float(fine)


@SETTINGS
@given(designs())
def test_a_stage_with_every_support_removed_has_five_rigid_body_modes(system):
    # Every central member's radial and torsional support removed (the ring's rotation stays
    # held by its bolts). K stays positive semi-definite with exactly five zero modes for any
    # N >= 3: zero energy needs every bearing and mesh deflection zero; the bearings fix each
    # planet's (zeta, eta), one mesh fixes its rotation, and the other leaves one condition
    # A + B cos(psi_n) + C sin(psi_n) = 0 on the 8 central coordinates (x, y of sun, ring and
    # carrier; u_s, u_c), with A, B, C linear in them (Lin & Parker's mesh deflections, equal
    # pressure angles). Over N >= 3 equally spaced planets that is 3 conditions: 8 - 3 = 5
    # (the stage's two translations, the gear train's turning, and two relative translations
    # of the floating members).
    stage = jg.lumped_stage(system)
    d = stage.dynamics

    def free(member):
        return eqx.tree_at(
            lambda c: (c.support_stiffness, c.torsional_stiffness),
            member,
            (0.0 * member.support_stiffness, 0.0 * member.torsional_stiffness),
        )

    dynamics = eqx.tree_at(
        lambda d: (d.sun, d.ring, d.carrier), d, (free(d.sun), free(d.ring), free(d.carrier))
    )
    m, k = (np.asarray(a) for a in stage_matrices(eqx.tree_at(lambda s: s.dynamics, stage, dynamics)))
    eig = np.linalg.eigvalsh(k / np.sqrt(np.outer(m, m)))
    assert eig.min() > -1e-10 * eig.max()
    assert int(np.sum(eig < 1e-10 * eig.max())) == 5
    assert eig[5] > 1e-6 * eig.max()  # the sixth is a vibration mode, clear of rounding
