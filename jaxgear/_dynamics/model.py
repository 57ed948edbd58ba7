"""The planetary stage as a nondimensional first-order ODE (paper §III.C).

$$M\\ddot q + (C + \\Omega_c G)\\dot q + (K_b - \\Omega_c^2 K_\\Omega)q
  + \\sum_n b_{sn} F_{sn} + b_{rn} F_{rn} = F,$$
$$F_{sn} = k_{sn}(t)\\,(b_{sn}^\\top q + e_{sn}(t)) + c_s\\,(b_{sn}^\\top\\dot q + \\dot e_{sn}(t))$$

(the same for the ring meshes), in the carrier frame (Lin & Parker 1999).
$k_{sn}$ is the energy-method stiffness at planet $n$'s own mesh phase;
$k_{rn}$ adds the flexible ring in series at the planet's current angle
from the nearest bolt, so the ring mesh is modulated as the planets pass the
bolts. Tooth separation, optionally: a mesh force is never tensile
($F = 0$ when $\\delta \\le 0$, and $F \\ge 0$).

Nondimensional form (so that float32 works): time $\\tau = t/T_m$ in mesh
periods ($T_m = 2\\pi/(z_r\\Omega_c)$), displacement $x = q/\\delta_{st}$ with
$\\delta_{st} = F_{ref}/\\bar k_{sp}$ the static sun-mesh deflection at the
nominal load $F_{ref} = T_{in}/(N r_{b,s})$, forces in units of $F_{ref}$.
The state is $y = (x, dx/d\\tau)$.
"""

import equinox as eqx
import jax.numpy as jnp

from .._core.chebyshev import Chebyshev
from .._core.custom_types import Array, MeshName
from .._core.linalg import solve
from .._gears.mesh import cycle_mean
from .._gears.pair_table import PairTable
from .._gears.phasing import mesh_phases
from .._system.errors import mesh_error_table, per_planet
from .._system.kinematics import carrier_speed, mesh_period, nominal_mesh_force
from .._system.members import StageDynamics
from .._system.stiffness import (
    StiffnessTables,
    stiffness_tables,
)
from .._system.system import PlanetarySystem
from .layout import Layout
from .matrices import (
    bearing_vectors,
    mass_vector,
    mesh_vectors,
    rotating_frame_matrices,
    support_stiffness_vector,
)


def _mesh_equivalent_mass(dyn: StageDynamics, mesh: MeshName):
    mp = dyn.planet.rotational_mass
    if mesh == "sun":
        other = dyn.sun.rotational_mass
    elif dyn.ring_rotation_held:
        return mp
    else:
        other = dyn.ring.rotational_mass
    return mp * other / (mp + other)


def _checked_tables(system: PlanetarySystem, tables: StiffnessTables | None, rigid_ring: bool):
    # Both meshes' pair stiffness and the ring's K_fr are fitted once (N/m); the cycle means
    # that set the scales and the mesh damping are read from those fits.
    if tables is None:
        return stiffness_tables(system, rigid_ring=rigid_ring)
    if (tables.ring_flex is None) != rigid_ring:
        raise ValueError(
            f"tables are invalid: their ring_flex is {'None' if tables.ring_flex is None else 'a fit'} "
            f"but rigid_ring={rigid_ring} (the ring's K_fr fit is there exactly when the ring is flexible)."
        )
    return tables


def _flex(tables: StiffnessTables) -> Chebyshev:
    # K_fr over one bolt span (the flexible ring's fit).
    assert tables.ring_flex is not None
    return tables.ring_flex


def _linear_parts(system: PlanetarySystem, layout: Layout):
    # Masses, the linear stiffness and damping (supports, bearings, the rotating frame's
    # gyroscopic and centripetal terms), and the mesh vectors, dimensional.
    g, dyn = system.gears, system.dynamics
    omega_c = carrier_speed(system)
    psi, alpha = g.planet_angles, g.operating_pressure_angle
    m = mass_vector(layout, dyn)
    bs, br = mesh_vectors(layout, psi, alpha, alpha)
    bz, be = bearing_vectors(layout, psi)
    k_sup = support_stiffness_vector(layout, dyn)
    kp = dyn.planet.bearing_stiffness
    gyro, k_om = rotating_frame_matrices(layout, m)
    k_lin = jnp.diag(k_sup) + kp * (bz.T @ bz + be.T @ be) - omega_c**2 * k_om
    zb = dyn.support_damping_ratio
    c_sup = 2 * zb * jnp.sqrt(k_sup * m)
    c_p = 2 * zb * jnp.sqrt(kp * dyn.planet.mass)
    c_lin = jnp.diag(c_sup) + c_p * (bz.T @ bz + be.T @ be) + omega_c * gyro
    return m, k_lin, c_lin, bs, br


def _mesh_damping(system: PlanetarySystem, tables: StiffnessTables, k_s_mean, span, rigid_ring: bool):
    # Each mesh's damping from its cycle-mean stiffness and the rotational masses in series;
    # the flexible ring's mean taken with K_fr at mid-span (one of the fit's nodes).
    g, dyn, order = system.gears, system.dynamics, system.quadrature_order
    ring_table = tables.ring
    if rigid_ring:
        k_r_mean = cycle_mean(g, "ring", ring_table, order)
    else:
        k_fr_mid = _flex(tables)(0.5 * span)
        k_r_mean = cycle_mean(g, "ring", lambda ph: 1.0 / (1.0 / ring_table(ph) + 1.0 / k_fr_mid), order)
    zm = dyn.mesh_damping_ratio
    c_s = 2 * zm * jnp.sqrt(k_s_mean * _mesh_equivalent_mass(dyn, "sun"))
    c_r = 2 * zm * jnp.sqrt(k_r_mean * _mesh_equivalent_mass(dyn, "ring"))
    return c_s, c_r


def _constant_forcing(system: PlanetarySystem, layout: Layout, dtype):
    # Input torque on the sun, load torque on the carrier, and the pin-hole errors through the
    # planet bearings (the carrier's run-out is fixed in the carrier frame: a pin error common
    # to every pin), N.
    g, err = system.gears, system.errors
    psi = g.planet_angles
    bz, be = bearing_vectors(layout, psi)
    kp = system.dynamics.planet.bearing_stiffness
    f = jnp.zeros(layout.size, dtype=dtype)
    t_in = system.operating.input_torque
    t_out = t_in * (1.0 + g.ring.n_teeth / g.sun.n_teeth)
    f = f.at[layout.index("u_s")].add(t_in / g.sun.base_radius)
    f = f.at[layout.index("u_c")].add(-t_out / g.center_distance)
    ecc_c, phase_c = err.carrier_eccentricity, err.carrier_eccentricity_phase
    pin_r = err.pin_radial + ecc_c * jnp.cos(phase_c - psi)
    pin_t = err.pin_tangential + ecc_c * jnp.sin(phase_c - psi)
    return f + kp * (bz.T @ pin_r + be.T @ pin_t)


class PlanetaryModel(eqx.Module):
    """The stage's vector field, nondimensional, ready for diffrax.

    Build it with `PlanetaryModel(system)`; `rigid_ring=True` drops the
    ring's structural compliance, `tooth_separation=True` turns on contact
    loss; `tables`, the system's `StiffnessTables` if already computed
    (`jaxgear._system.stiffness.stiffness_tables`: the solvers compute them in
    their own compiled programs, shared by every entry point), else computed
    here. Fields are precomputed arrays (the stiffness interpolants carry the
    system's parameters, so gradients flow through them).

    **Use:** `model.vector_field(t, y, args)` with `t` in mesh periods;
    `model.y0` (static deflection under the mean stiffness, at rest);
    `model.mesh_forces(t, y)` → `(F_sun, F_ring)` in N, shape `(..., planets)`;
    `model.time_scale` (s), `model.displacement_scale` (m),
    `model.force_scale` (N).
    """

    layout: Layout
    time_scale: Array
    displacement_scale: Array
    force_scale: Array
    mass: Array
    k_lin: Array
    c_lin: Array
    b_sun: Array
    b_ring: Array
    c_sun: Array
    c_ring: Array
    f_const: Array
    sun_table: PairTable
    ring_table: PairTable
    ring_flex: Chebyshev | None
    gamma_sun: Array
    gamma_ring: Array
    bolt_angle0: Array
    bolt_span: Array
    bolt_rate: Array
    planet_angles: Array
    sun_mesh_angles: Array
    pressure_angle: Array
    sun_error: Array
    ring_error: Array
    sun_error_phase: Array
    ring_error_phase: Array
    ecc: Array
    ecc_phase: Array
    ecc_rate: Array
    static_sun: Array
    static_ring: Array
    planet_ecc: Array
    planet_ecc_phase: Array
    planet_rate: Array
    ring_ecc: Array
    ring_ecc_phase: Array
    tooth_separation: bool = eqx.field(static=True)

    def __init__(
        self,
        system: PlanetarySystem,
        *,
        rigid_ring: bool = False,
        tooth_separation: bool = False,
        tables: StiffnessTables | None = None,
    ):
        g, dyn = system.gears, system.dynamics
        layout = Layout(g.n_planets, dyn.ring_rotation_held)
        t_m, f_ref = mesh_period(system), nominal_mesh_force(system)
        tables = _checked_tables(system, tables, rigid_ring)
        span = 2 * jnp.pi / system.ring_structure.n_bolts
        # The static sun-mesh deflection at the nominal load is the displacement scale.
        k_ref = cycle_mean(g, "sun", tables.sun, system.quadrature_order)
        d_st = f_ref / k_ref
        stiff = d_st / f_ref  # N/m -> nondimensional
        m, k_lin, c_lin, bs, br = _linear_parts(system, layout)
        c_s, c_r = _mesh_damping(system, tables, k_ref, span, rigid_ring)
        f = _constant_forcing(system, layout, m.dtype)

        self.sun_table = tables.sun.scaled(stiff)
        self.ring_table = tables.ring.scaled(stiff)
        self.ring_flex = None if rigid_ring else _flex(tables).scaled(stiff)
        self.layout = layout
        self.time_scale = t_m
        self.displacement_scale = d_st
        self.force_scale = f_ref
        self.mass = m * d_st / (t_m**2 * f_ref)
        self.k_lin = k_lin * stiff
        self.c_lin = c_lin * d_st / (t_m * f_ref)
        self.b_sun, self.b_ring = bs, br
        self.c_sun = c_s * d_st / (t_m * f_ref)
        self.c_ring = c_r * d_st / (t_m * f_ref)
        self.f_const = f / f_ref
        self._set_geometry(system, span)
        self._set_errors(system, d_st)
        self.tooth_separation = tooth_separation

    def _set_geometry(self, system: PlanetarySystem, span):
        # Mesh phases, planet and bolt angles and the members' turn rates in the carrier frame.
        g = system.gears
        psi, alpha = g.planet_angles, g.operating_pressure_angle
        self.gamma_sun, self.gamma_ring = mesh_phases(g)
        self.bolt_angle0 = system.bolt_phase + psi
        self.bolt_span = jnp.asarray(span)
        self.bolt_rate = jnp.asarray(2 * jnp.pi / g.ring.n_teeth)  # rad of carrier turn per mesh period
        self.planet_angles = psi
        self.sun_mesh_angles = psi - alpha  # psi_sn
        self.pressure_angle = jnp.asarray(alpha)
        # Turn rates relative to the carrier, rad per mesh period: sun +, planets -, ring - (carrier frame).
        self.ecc_rate = jnp.asarray(2 * jnp.pi / g.sun.n_teeth)
        self.planet_rate = jnp.asarray(2 * jnp.pi / g.planet.n_teeth)

    def _set_errors(self, system: PlanetarySystem, d_st):
        # The error model's inputs, nondimensional: mesh errors as (planets, harmonics) tables,
        # run-outs, and the tooth thickness as a static closure of both meshes.
        g, err, n_p = system.gears, system.errors, system.gears.n_planets
        sun_amp, self.sun_error_phase = mesh_error_table(err.sun_mesh_error, err.sun_mesh_error_phase, n_p)
        ring_amp, self.ring_error_phase = mesh_error_table(
            err.ring_mesh_error, err.ring_mesh_error_phase, n_p
        )
        self.sun_error, self.ring_error = sun_amp / d_st, ring_amp / d_st
        self.ecc = err.sun_eccentricity / d_st
        self.ecc_phase = err.sun_eccentricity_phase
        # A thicker planet tooth closes both meshes earlier by (ds/2) cos(alpha): the thickness
        # at the reference circle, so the standard pressure angle, whatever the shifts.
        thick = per_planet(err.tooth_thickness_error, n_p)
        self.static_sun = 0.5 * thick * jnp.cos(g.sun.pressure_angle) / d_st
        self.static_ring = 0.5 * thick * jnp.cos(g.ring.pressure_angle) / d_st
        self.planet_ecc = per_planet(err.planet_eccentricity, n_p) / d_st
        self.planet_ecc_phase = per_planet(err.planet_eccentricity_phase, n_p)
        self.ring_ecc = err.ring_eccentricity / d_st
        self.ring_ecc_phase = err.ring_eccentricity_phase

    # --- pieces of the vector field ------------------------------------
    def stiffness(self, t, offsets=None):
        """Nondimensional mesh stiffnesses `(k_sun, k_ring)`, shape `(..., planets)`, at time `t`.

        `offsets` (segments,), optional: whole numbers of mesh periods added to
        a scalar `t`; the tooth-pair stiffness repeats every mesh period, so it
        is evaluated once and only the bolt-dependent ring compliance per
        offset. Shape then `(segments, planets)`.
        """
        t = jnp.asarray(t)[..., None]
        k_s = self.sun_table(t + self.gamma_sun)
        k_r = self.ring_table(t + self.gamma_ring)
        t_bolt = t[..., 0]
        if offsets is not None:
            shape = offsets.shape + k_s.shape[-1:]
            k_s, k_r = jnp.broadcast_to(k_s, shape), jnp.broadcast_to(k_r, shape)
            t_bolt = t_bolt + offsets
        if self.ring_flex is not None:
            k_fr = self.ring_flex(self.bolt_angles(t_bolt))
            k_r = 1.0 / (1.0 / k_r + 1.0 / k_fr)
        return k_s, k_r

    def bolt_angles(self, t):
        """Each planet's angle from the bolt behind it, in $[0, 2\\pi/n_b)$, at time `t`."""
        t = jnp.asarray(t)[..., None]
        return jnp.mod(self.bolt_angle0 + self.bolt_rate * t, self.bolt_span)

    def excitation(self, t, offsets=None):
        """Mesh errors $(e_s, \\dot e_s, e_r, \\dot e_r)$ per planet, nondimensional, at time `t`.

        `offsets` as in `stiffness`: the mesh-frequency errors are evaluated
        once, the run-outs per offset. Each error is a displacement $d$ of a
        member's teeth, seen by a mesh as $b \\cdot d$ with the mesh's row $b$
        (`jaxgear/_dynamics/matrices.py`): the sun's and the ring's translation,
        $\\delta \\mathrel{+}= E\\sin(\\phi - \\psi_{sn})$ resp. $E\\sin(\\phi - \\psi_{rn})$;
        a planet's, in its $(\\zeta, \\eta)$ frame, $-E\\sin(\\phi + \\alpha_s)$ on the
        sun mesh and $-E\\sin(\\phi - \\alpha_r)$ on the ring mesh, with $\\phi$ the
        run-out's angle at time $t$ in the carrier frame.
        """
        t = jnp.asarray(t)[..., None]
        w = 2 * jnp.pi

        def mesh_error(amp, phase, gamma):  # sum over harmonics h of E sin(2 pi h (t + gamma) + beta)
            h = jnp.arange(1, amp.shape[-1] + 1, dtype=amp.dtype)
            arg = w * h * (t + gamma)[..., None] + phase
            return jnp.sum(amp * jnp.sin(arg), -1), jnp.sum(amp * w * h * jnp.cos(arg), -1)

        e_s, de_s = mesh_error(self.sun_error, self.sun_error_phase, self.gamma_sun)
        e_r, de_r = mesh_error(self.ring_error, self.ring_error_phase, self.gamma_ring)
        e_s, e_r = e_s + self.static_sun, e_r + self.static_ring
        if offsets is not None:
            t = t + offsets[:, None]
            shape = offsets.shape + e_s.shape[-1:]
            e_r, de_r = jnp.broadcast_to(e_r, shape), jnp.broadcast_to(de_r, shape)

        def run_out(amp, phase, rate, direction):  # E sin(phase + rate t - direction) and its rate
            arg = phase + rate * t - direction
            return amp * jnp.sin(arg), amp * rate * jnp.cos(arg)

        alpha_s = alpha_r = self.pressure_angle
        parts_s = [
            run_out(self.ecc, self.ecc_phase, self.ecc_rate, self.sun_mesh_angles),
            run_out(-self.planet_ecc, self.planet_ecc_phase, -self.planet_rate, -alpha_s),
        ]
        parts_r = [
            run_out(self.ring_ecc, self.ring_ecc_phase, -self.bolt_rate, self.planet_angles + alpha_r),
            run_out(-self.planet_ecc, self.planet_ecc_phase, -self.planet_rate, alpha_r),
        ]
        for e, de in parts_s:
            e_s, de_s = e_s + e, de_s + de
        for e, de in parts_r:
            e_r, de_r = e_r + e, de_r + de
        return e_s, de_s, e_r, de_r

    def forces_and_deflections(self, t, x, v):
        """Nondimensional mesh forces and deflections `(F_s, F_r, d_s, d_r)`, each `(..., planets)`."""
        k_s, k_r = self.stiffness(t)
        e_s, de_s, e_r, de_r = self.excitation(t)
        d_s = x @ self.b_sun.T + e_s
        d_r = x @ self.b_ring.T + e_r
        f_s = k_s * d_s + self.c_sun * (v @ self.b_sun.T + de_s)
        f_r = k_r * d_r + self.c_ring * (v @ self.b_ring.T + de_r)
        if self.tooth_separation:
            f_s = jnp.where(d_s > 0, jnp.maximum(f_s, 0.0), 0.0)
            f_r = jnp.where(d_r > 0, jnp.maximum(f_r, 0.0), 0.0)
        return f_s, f_r, d_s, d_r

    def field_and_forces(self, t, y):
        """`(dy/dtau, F_sun, F_ring)`: the vector field and the nondimensional mesh forces it used."""
        n = self.layout.size
        x, v = y[:n], y[n:]
        f_s, f_r, _, _ = self.forces_and_deflections(t, x, v)
        q = self.f_const - self.k_lin @ x - self.c_lin @ v - self.b_sun.T @ f_s - self.b_ring.T @ f_r
        return jnp.concatenate([v, q / self.mass]), f_s, f_r

    def vector_field(self, t, y, args=None):
        """$dy/d\\tau$ for $y = (x, x')$; `t` in mesh periods. Signature for `diffrax.ODETerm`."""
        del args
        return self.field_and_forces(t, y)[0]

    def mesh_forces(self, t, y):
        """Dynamic mesh forces `(F_sun, F_ring)` in N, shape `(..., planets)`, for states `y` at times `t`."""
        n = self.layout.size
        x, v = y[..., :n], y[..., n:]
        f_s, f_r, _, _ = self.forces_and_deflections(t, x, v)
        return f_s * self.force_scale, f_r * self.force_scale

    def mesh_deflections(self, t, y):
        """Mesh deflections `(delta_sun, delta_ring)` in m, including the errors."""
        n = self.layout.size
        x, v = y[..., :n], y[..., n:]
        _, _, d_s, d_r = self.forces_and_deflections(t, x, v)
        return d_s * self.displacement_scale, d_r * self.displacement_scale

    def mean_stiffness_matrix(self):
        """Nondimensional stiffness with the meshes at their mean over one cycle (at $t = 0$'s bolt angles)."""
        ph = (jnp.arange(64) + 0.5) / 64
        k_s = jnp.mean(self.sun_table(ph[:, None] + self.gamma_sun), axis=0)
        k_r = jnp.mean(self.ring_table(ph[:, None] + self.gamma_ring), axis=0)
        if self.ring_flex is not None:
            k_r = 1.0 / (1.0 / k_r + 1.0 / self.ring_flex(self.bolt_angles(0.0)))
        return self.k_lin + (self.b_sun.T * k_s) @ self.b_sun + (self.b_ring.T * k_r) @ self.b_ring

    @property
    def y0(self):
        """Static deflection under the mean mesh stiffness, at rest (nondimensional)."""
        x0 = solve(self.mean_stiffness_matrix(), self.f_const)
        return jnp.concatenate([x0, jnp.zeros_like(x0)])
