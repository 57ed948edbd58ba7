"""The paper preset and its documented assumptions."""

import jax
import jax.numpy as jnp
import pytest

import jaxgear as jg

from helpers import assert_close


def test_table_one_values(paper):
    g = paper.gears
    assert (g.sun.n_teeth, g.planet.n_teeth, g.ring.n_teeth) == (48, 57, 162)
    for gear in (g.sun, g.planet, g.ring):
        assert float(gear.module) == 3.5e-3
        assert float(gear.face_width) == 88e-3
        assert float(gear.pressure_angle) == pytest.approx(0.3490658503988659, rel=1e-15)
    assert float(paper.ring_structure.sleeve_height) == 66e-3


# Where each assumption of the preset lives in the built system.
_WHERE = {
    "n_planets": lambda s: s.n_planets,
    "youngs_modulus": lambda s: s.material.youngs_modulus,
    "poisson_ratio": lambda s: s.material.poisson_ratio,
    "density": lambda s: s.material.density,
    "fillet_radius_coefficient": lambda s: s.gears.sun.fillet_radius_coefficient,
    "sun_bore_radius": lambda s: s.gears.sun.rim_radius,
    "planet_bore_radius": lambda s: s.gears.planet.rim_radius,
    "ring_rim_thickness": lambda s: s.gears.ring.rim_radius - s.gears.ring.root_radius,
    "sleeve_thickness": lambda s: s.ring_structure.sleeve_thickness,
    "ring_rotation": lambda s: 0.0 if s.dynamics.ring_rotation_held else 1.0,
    "ring_rotational_mass": lambda s: s.dynamics.ring.rotational_mass,
    "mesh_damping_ratio": lambda s: s.dynamics.mesh_damping_ratio,
    "support_damping_ratio": lambda s: s.dynamics.support_damping_ratio,
    "input_speed": lambda s: s.operating.input_speed,
    "input_torque": lambda s: s.operating.input_torque,
    "pin_tangential": lambda s: s.errors.pin_tangential[0],
    "mesh_error": lambda s: s.errors.ring_mesh_error,
    "n_bolts": lambda s: s.ring_structure.n_bolts,
}


def test_every_assumption_is_the_value_the_preset_uses(paper):
    # PAPER_ASSUMPTIONS is the one place the preset's unstated values live: each
    # one is the number the built system holds (a table that drifted from the
    # code would fail here), and every assumption is accounted for.
    assert {a.name for a in jg.PAPER_ASSUMPTIONS} == set(_WHERE)
    for a in jg.PAPER_ASSUMPTIONS:
        assert_close(_WHERE[a.name](paper), a.value, rtol=1e-12, name=a.name)


def test_overrides_pass_traced_values():
    # jax.grad through paper_system(face_width=b): the face width is a float leaf (jitted: one
    # program, where eager the tables' JVP and its transpose compile as programs of their own).
    g = jax.jit(jax.grad(lambda b: jg.mean_mesh_stiffness(jg.paper_system(face_width=b), "sun")))(0.088)
    k = jg.mean_mesh_stiffness(jg.paper_system(), "sun")
    assert float(g) == pytest.approx(float(k) / 0.088, rel=1e-10)  # exactly linear in B


def test_overrides_apply(paper):
    s = jg.paper_system(n_planets=5, sleeve_thickness=9e-3, n_bolts=30)
    assert s.n_planets == 5 and s.ring_structure.n_bolts == 30
    assert float(s.ring_structure.sleeve_thickness) == 9e-3
    assert jnp.shape(s.gears.planet_angles) == (5,)


_BAD_TYPES = """
import jax
jax.config.update("jax_enable_x64", True)
import jaxgear as jg
s = jg.paper_system()
cases = [
    (lambda: jg.paper_system(n_bolts=12.0), "n_bolts=12.0 is invalid: it must be a Python int"),
    (lambda: jg.simulate(s, method="shoot"), "method='shoot' is invalid: it must be 'transient' or 'periodic'"),
    (
            lambda: jg.simulate(s, method=jg.Periodic(adjoint="sideways")),
            "adjoint='sideways' is invalid: it must be 'reverse', 'forward'",
        ),
    (lambda: jg.sensitivity(s, ["sleeve_thickness"], mode="sideways"), "mode='sideways' is invalid"),
    (lambda: jg.Transient(periods=-1), "Transient.periods=-1 is invalid: it must be >= 0"),
    (
        lambda: jg.SpurGear(48.5, module=3.5e-3, pressure_angle=0.35, face_width=0.088, rim_radius=0.03),
        "n_teeth (external gear)=48.5 is invalid: it must be a Python int",
    ),
    (lambda: jg.RingStructure(6e-3, 66e-3, 24, model="fem"), "model='fem' is invalid: it must be one of"),
    (lambda: jg.mesh_stiffness(s, "planet"), "mesh='planet' is invalid: it must be 'sun' or 'ring'"),
]
for make, message in cases:
    try:
        make()
    except ValueError as e:
        assert message in str(e), (message, str(e))
    else:
        raise AssertionError("no ValueError: " + message)
print("ok", len(cases))
"""


def test_bad_types_raise_value_errors_without_the_type_checker():
    # This suite runs jaxtyping's runtime type checker, which rejects a value of
    # the wrong type before jaxgear sees it. A user runs without it: there the
    # library's own ValueError must name the parameter, the value and the rule.
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _BAD_TYPES], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok 8"
