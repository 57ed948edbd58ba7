"""The bad-input catalogue (docs/validation.md K): every class of bad input a public constructor or
function meets is rejected with a `ValueError` whose message names the parameter, its value and the rule."""

import math
import pathlib
import re
from collections.abc import Callable
from typing import NamedTuple

import jax
import numpy as np
import pytest

import jaxgear as jg

from helpers import paper_ring_system

M, ALPHA, B = 3.5e-3, math.radians(20.0), 88e-3


def _gear(z, internal=False, **kw):
    rim = M * z / 2 + (2 * M if internal else -3 * M)
    base = dict(
        module=M,
        pressure_angle=ALPHA,
        face_width=B,
        rim_radius=rim,
        internal=internal,
        fillet_radius_coefficient=0.25,
    )
    base.update(kw)
    return jg.SpurGear(z, **base)


def _errors(**kw):
    base = dict(
        sun_mesh_error=0.0,
        ring_mesh_error=0.0,
        sun_mesh_error_phase=0.0,
        ring_mesh_error_phase=0.0,
        pin_radial=np.zeros(3),
        pin_tangential=np.zeros(3),
    )
    base.update(kw)
    return jg.ErrorModel(**base)


def _dynamics(**kw):
    base = dict(
        sun=jg.CentralMember(9.5, 9.0, 1e8, 1e8),
        ring=jg.CentralMember(30.6, 30.6, 5e9, 0.0),
        carrier=jg.CentralMember(10.7, 11.6, 1e8, 0.0),
        planet=jg.PlanetMember(8.8, 7.2, 4.5e7),
        mesh_damping_ratio=0.07,
        support_damping_ratio=0.05,
    )
    base.update(kw)
    return jg.StageDynamics(**base)


class Case(NamedTuple):
    id: str
    what: str
    make: Callable
    match: str  # a regex over the message: parameter, value and rule


CATALOGUE = [
    # The gear
    Case("teeth_too_few", "fewer than 3 teeth", lambda: _gear(2), r"n_teeth \(external gear\)=2 .*>= 3"),
    Case(
        "teeth_not_integer",
        "a tooth count that is not an integer",
        lambda: _gear(48.5),
        r"n_teeth.*48\.5.*int",
    ),
    Case("module_negative", "negative module", lambda: _gear(48, module=-1e-3), r"module=-0\.001.*> 0"),
    Case("face_width_zero", "zero face width", lambda: _gear(48, face_width=0.0), r"face_width=0.*> 0"),
    Case(
        "face_width_nan",
        "non-finite face width",
        lambda: _gear(48, face_width=float("nan")),
        r"face_width=nan.*finite",
    ),
    Case(
        "pressure_angle_range",
        "pressure angle outside (0, 60°)",
        lambda: _gear(48, pressure_angle=1.2),
        r"pressure_angle=1\.2.*\(0, pi/3\)",
    ),
    Case(
        "profile_shift_range",
        "|profile shift| >= 1.5",
        lambda: _gear(48, profile_shift=1.6),
        r"profile_shift=1\.6.*< 1\.5",
    ),
    Case(
        "fillet_negative",
        "negative rack tip radius",
        lambda: _gear(48, fillet_radius_coefficient=-0.1),
        r"fillet_radius_coefficient=-0\.1.*>= 0",
    ),
    Case(
        "bore_above_root",
        "a bore radius above the root circle",
        lambda: _gear(48, rim_radius=0.1),
        r"rim_radius=0\.1.*bore radius.*below the root radius",
    ),
    Case(
        "ring_rim_inside_root",
        "a ring rim radius inside its root circle",
        lambda: _gear(162, True, rim_radius=0.28),
        r"rim_radius=0\.28.*exceed the root radius",
    ),
    Case(
        "undercut",
        "an undercut pinion (z = 12, x = 0)",
        lambda: _gear(12),
        r"n_teeth=12 is invalid: the gear is undercut.*z >= ",
    ),
    # The planetary set
    Case(
        "coaxiality",
        "z_r != z_s + 2 z_p",
        lambda: jg.PlanetaryGears(_gear(48), _gear(57), _gear(160, True), 3),
        r"ring n_teeth=160 is invalid: coaxiality requires z_r = z_s \+ 2 z_p",
    ),
    Case(
        "assembly",
        "(z_s + z_r)/N not an integer",
        lambda: jg.paper_system(n_planets=4),
        r"n_planets=4 is invalid: .*\(z_s \+ z_r\)/N is an integer",
    ),
    Case(
        "planets_overlap",
        "adjacent planets overlap",
        lambda: jg.paper_system(n_planets=7),
        r"n_planets=7 is invalid: adjacent planets overlap; the rule 2 a sin\(pi/N\) > 2 r_a,p",
    ),
    Case(
        "pressure_angles_differ",
        "gears of one set with different pressure angles",
        lambda: jg.PlanetaryGears(_gear(48), _gear(57), _gear(162, True, pressure_angle=0.4), 3),
        r"pressure_angle is invalid: sun, planet and ring must share it",
    ),
    Case(
        "shifts_centre_distance",
        "profile shifts that give the two meshes of a planet different centre distances",
        lambda: jg.PlanetaryGears(_gear(48, profile_shift=0.1), _gear(57), _gear(162, True), 3),
        r"profile_shift is invalid: .*x_r - x_p = x_s \+ x_p.*x_s=0\.1.*x_r = x_s \+ 2 x_p = 0\.1",
    ),
    Case(
        "contact_ratio",
        "a contact ratio below 1",
        lambda: jg.PlanetaryGears(
            _gear(48, addendum_coefficient=0.3), _gear(57, addendum_coefficient=0.3), _gear(162, True), 3
        ),
        r"contact ratio of the sun mesh = [\d.]+ is invalid: it must be >= 1",
    ),
    Case(
        "interference",
        "fillet interference (ISO 53 profile A tip radius)",
        lambda: jg.PlanetaryGears(
            _gear(48, fillet_radius_coefficient=0.38),
            _gear(57, fillet_radius_coefficient=0.38),
            _gear(162, True, fillet_radius_coefficient=0.38),
            3,
        ),
        r"mesh is invalid: the \w+ contact reaches radius [\d.]+ mm, (inside|outside) its form radius"
        r".*remedy: lower the \w+'s addendum_coefficient",
    ),
    Case(
        "gear_kinds",
        "an internal gear as the sun",
        lambda: jg.PlanetaryGears(_gear(162, True), _gear(57), _gear(162, True), 3),
        r"gear kinds are invalid: .*sun.internal=True",
    ),
    # Material and ring structure
    Case("poisson_range", "Poisson's ratio >= 0.5", lambda: jg.Material(206e9, 0.5), r"poisson_ratio=0\.5"),
    Case(
        "modulus_negative",
        "non-positive Young's modulus",
        lambda: jg.Material(-1.0, 0.3),
        r"youngs_modulus=-1(\.0)? is invalid: it must be > 0",
    ),
    Case(
        "sleeve_negative",
        "non-positive sleeve thickness",
        lambda: jg.RingStructure(-1e-3, 66e-3, 24),
        r"sleeve_thickness=-0\.001.*> 0",
    ),
    Case("bolts_too_few", "fewer than 2 bolts", lambda: jg.RingStructure(6e-3, 66e-3, 1), r"n_bolts=1.*>= 2"),
    Case(
        "ring_model",
        "an unknown ring model",
        lambda: jg.RingStructure(6e-3, 66e-3, 24, model="fem"),
        r"model='fem' is invalid: it must be one of \('solid', 'paper'\)",
    ),
    Case(
        "sleeve_thicker_than_rim",
        "a sleeve thicker than the rim",
        lambda: jg.paper_system(sleeve_thickness=30e-3),
        r"sleeve_thickness=0\.03.*rim",
    ),
    Case(
        "more_bolts_than_teeth",
        "more bolts than ring teeth",
        lambda: jg.paper_system(n_bolts=163),
        r"n_bolts=163 is invalid: at most one bolt per ring tooth",
    ),
    # Members, damping, operating point
    Case(
        "mass_negative",
        "a negative mass",
        lambda: jg.CentralMember(-1.0, 1.0, 1e8, 0.0),
        r"mass=-1(\.0)? is invalid: it must be > 0",
    ),
    Case(
        "bearing_negative",
        "a negative bearing stiffness",
        lambda: jg.PlanetMember(8.8, 7.2, -1.0),
        r"bearing_stiffness=-1(\.0)? is invalid: it must be >= 0",
    ),
    Case(
        "damping_negative",
        "a negative damping ratio",
        lambda: _dynamics(mesh_damping_ratio=-0.01),
        r"mesh_damping_ratio=-0\.01.*>= 0",
    ),
    Case(
        "speed_zero",
        "a zero input speed",
        lambda: jg.OperatingPoint(0.0, 3000.0),
        r"input_speed=0(\.0)? is invalid: it must be > 0",
    ),
    Case(
        "torque_negative",
        "a negative input torque",
        lambda: jg.OperatingPoint(157.0, -1.0),
        r"input_torque=-1(\.0)? is invalid: it must be > 0",
    ),
    # Errors
    Case(
        "mesh_error_negative",
        "a negative mesh-error amplitude",
        lambda: _errors(sun_mesh_error=-1e-6),
        r"sun_mesh_error=-1e-06.*>= 0",
    ),
    Case(
        "phase_nan",
        "a non-finite error phase",
        lambda: _errors(ring_mesh_error_phase=float("nan")),
        r"ring_mesh_error_phase=nan.*finite",
    ),
    Case(
        "pins_shape",
        "pin errors of different shapes",
        lambda: _errors(pin_radial=np.zeros(2)),
        r"pin_radial \(shape \(2,\)\) and pin_tangential \(shape \(3,\)\) are invalid",
    ),
    Case(
        "errors_for_planets",
        "per-planet errors that do not fit the planet count",
        lambda: jg.paper_system(errors=_errors(pin_radial=np.zeros(4), pin_tangential=np.zeros(4))),
        r"pin_radial has shape \(4,\), which is invalid: it must be \(n_planets,\) = \(3,\)",
    ),
    Case(
        "run_out_shape",
        "a run-out that is not a scalar",
        lambda: _errors(sun_eccentricity=np.zeros(3)),
        r"sun_eccentricity has shape \(3,\), which is invalid: it must be a scalar",
    ),
    # System-level functions
    Case(
        "preset_override",
        "an unknown preset override",
        lambda: jg.paper_system(wrong=1),
        r"paper_system got unknown override\(s\) \['wrong'\]; allowed",
    ),
    Case(
        "parameter_name",
        "an unknown parameter name",
        lambda: jg.replace(jg.paper_system(), sleeve=1.0),
        r"parameter 'sleeve' is invalid: it must be one of",
    ),
    Case(
        "parameter_nan",
        "a non-finite parameter value",
        lambda: jg.replace(jg.paper_system(), input_torque=float("inf")),
        r"input_torque=inf is invalid: it must be finite",
    ),
    Case(
        "quadrature_order",
        "a quadrature order below 2",
        lambda: jg.paper_system(quadrature_order=1),
        r"quadrature_order=1 is invalid: it must be an int >= 2",
    ),
    Case(
        "mesh_name",
        "a mesh that is neither sun nor ring",
        lambda: jg.mesh_stiffness(jg.paper_system(), "planet"),
        r"mesh='planet' is invalid",
    ),
    Case(
        "method",
        "an unknown solution method",
        lambda: jg.load_sharing(paper_ring_system(), method="steady"),
        r"method='steady' is invalid: it must be 'transient' or 'periodic'",
    ),
    Case(
        "adjoint",
        "an unknown adjoint",
        lambda: jg.load_sharing(paper_ring_system(), method=jg.Periodic(adjoint="backward")),
        r"adjoint='backward' is invalid",
    ),
    Case(
        "sweep_chunk",
        "a sweep chunk size of 0",
        lambda: jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, chunk_size=0),
        r"chunk_size=0 is invalid",
    ),
    Case(
        "sweep_output",
        "an unknown sweep output",
        lambda: jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, outputs=["worst"]),
        r"outputs: 'worst'",
    ),
    Case(
        "sweep_batch",
        "an unknown way of batching a sweep",
        lambda: jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, batch="pmap"),
        r"batch='pmap' is invalid: it must be one of \['auto', 'map', 'vmap'\]",
    ),
    Case(
        "sweep_workers",
        "no chunk calls at once in a sweep",
        lambda: jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, workers=0),
        r"workers=0 is invalid: it must be an integer >= 1",
    ),
    Case(
        "tolerance_field",
        "a tolerance of a field the error model does not have",
        lambda: jg.Tolerance.uniform("backlash", 1e-6),
        r"field='backlash' is invalid: it must be an ErrorModel field",
    ),
    Case(
        "tolerance_width",
        "a negative tolerance width",
        lambda: jg.Tolerance.normal("pin_radial", -1e-6),
        r"width=-1e-06 is invalid: it must be finite and >= 0",
    ),
    Case(
        "tolerance_samples",
        "zero Monte Carlo samples",
        lambda: jg.tolerance_study(
            paper_ring_system(), [jg.Tolerance.uniform("pin_radial", 1e-6)], 0, jax.random.key(0)
        ),
        r"n_samples=0 is invalid: it must be >= 1",
    ),
    Case(
        "optimise_budget",
        "a design with no evaluations allowed",
        lambda: jg.optimise(paper_ring_system(), max_evaluations=0),
        r"max_evaluations=0 is invalid: it must be >= 1",
    ),
    Case(
        "design_variable_bounds",
        "a design variable's bounds in the wrong order",
        lambda: jg.optimise(
            paper_ring_system(), variables={"sleeve_height": (0.1, 0.04)}, objective=jg.SleeveMass()
        ),
        r"variables\['sleeve_height'\]=\(0\.1, 0\.04\) is invalid: the upper bound must exceed the lower",
    ),
    Case(
        "design_limit",
        "a design limit with both an upper and a lower bound",
        lambda: jg.Limit(jg.SleeveMass(), upper=5.0, lower=1.0),
        r"Limit\(upper=5\.0, lower=1\.0\) is invalid: give exactly one of them",
    ),
    Case(
        "design_term_output",
        "a load-sharing coefficient term of an unknown output",
        lambda: jg.Coefficient("worst"),
        r"output='worst' is invalid: it must be one of",
    ),
    Case(
        "pareto_points",
        "a Pareto front of two points",
        lambda: jg.pareto(
            paper_ring_system(),
            (jg.SleeveMass(), jg.RingDeflection()),
            {"sleeve_height": (0.04, 0.1)},
            points=2,
        ),
        r"points=2 is invalid: it must be >= 3",
    ),
    Case(
        "pareto_epsilons",
        "a Pareto bound that is not finite",
        lambda: jg.pareto(
            paper_ring_system(),
            (jg.SleeveMass(), jg.RingDeflection()),
            {"sleeve_height": (0.04, 0.1)},
            epsilons=[float("nan")],
        ),
        r"epsilons=\[nan\] is invalid: it must be a non-empty 1-D sequence of finite, non-zero values",
    ),
    Case(
        "tooth_profile",
        "an unknown tooth profile",
        lambda: jg.ToothModel(profile="fillet"),
        r"profile='fillet' is invalid: it must be one of \('generated', 'involute'\)",
    ),
    Case(
        "tooth_plane",
        "an unknown elastic plane",
        lambda: jg.ToothModel(plane="membrane"),
        r"plane='membrane' is invalid: it must be one of \('auto', 'strain', 'stress'\)",
    ),
    Case(
        "tooth_ring_root",
        "an unknown ring-tooth root",
        lambda: jg.ToothModel(ring_root="hub"),
        r"ring_root='hub' is invalid: it must be one of \('structure', 'rim'\)",
    ),
    Case(
        "ring_root_with_flexible_ring",
        "the ring tooth's root on its rim beside a flexible ring",
        lambda: jg.mesh_stiffness(jg.paper_system(tooth_model=jg.ToothModel(ring_root="rim")), "ring"),
        r"tooth_model.ring_root='rim' is invalid with a flexible ring: .* \(rule: use it with rigid_ring=True",
    ),
    Case(
        "cutter_too_large",
        "a pinion-type cutter too large for its internal gear",
        lambda: _gear(60, True, cutter_teeth=55),
        r"cutter_teeth=55 is invalid: .*z - z0 >= 10",
    ),
    Case(
        "design_file_key",
        "a design file with an unknown key (the corpus of tests/test_design_file.py)",
        lambda: jg.override_design(jg.paper_system(), {"sun.modul_mm": "3"}),
        r"sun\.modul_mm: unknown key in \[sun\]",
    ),
]


# Values of the wrong type: this suite's runtime type checker (jaxtyping + beartype) fires first,
# with a TypeError naming the parameter and the value; without it (a user's process) the package's
# own ValueError comes (tests/test_system.py checks those in a process without the checker).
TYPED = {
    "teeth_not_integer": ("n_teeth", 48.5),
    "ring_model": ("model", "fem"),
    "mesh_name": ("mesh", "planet"),
    "method": ("method", "steady"),
    "adjoint": ("adjoint", "backward"),
}


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_bad_input_is_rejected_naming_parameter_value_and_rule(case):
    with pytest.raises((ValueError, TypeError)) as info:
        case.make()
    message = " ".join(str(info.value).split())
    if isinstance(info.value, ValueError):
        assert re.search(case.match, message), f"{case.match!r} not in {message!r}"
    else:
        assert case.id in TYPED, f"{case.id}: a TypeError where a ValueError was expected: {message[:300]}"
        name, value = TYPED[case.id]
        assert name in message and repr(value) in message, message[:500]


def test_the_catalogue_is_large_and_documented():
    assert len(CATALOGUE) >= 30 and len({c.id for c in CATALOGUE}) == len(CATALOGUE)
    text = (pathlib.Path(__file__).resolve().parent.parent / "docs" / "validation.md").read_text()
    for case in CATALOGUE:
        assert f"| `{case.id}` |" in text, case.id
