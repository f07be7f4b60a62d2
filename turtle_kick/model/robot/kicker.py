"""
The shot from trigger to release: robot inputs -> initial ball state q0 (section III).

One shot is a hybrid automaton (Fig. 4) with the continuous state

    [x y z vx vy vz wx wy wz]  ball (base_link, SI),  s, s'  plunger stroke and rate,
    lambda  coil flux linkage,  V_c  capacitor voltage

and four modes: *contact* (the tip presses on the ball), *sticking* (the contact does not slip),
*stopped* (the plunger is on its end stop) and *empty* (the capacitor is at 0 V). The flows are
those of :mod:`.solenoid` (capacitor and coil), :mod:`.lever` (plunger and lever, eq. 19) and
:mod:`.contact` (eq. 20-21): the normal force k_b delta + d_b delta_dot along
n_hat = (r_b - r_t) / |r_b - r_t|, the friction of eq. (21) at the ball's surface under the tip,
and their reaction on the tip. While sticking, the friction is the force that keeps the slip
from changing: with the slip rate b it would have without friction and the contact's
tangential mobility W = (1/m + R_b^2 / I_G) 1 + (g^2 / M) j j^T (ball plus lever),
F_stick = -(P W P)^+ (b + slip / tau), P the projection onto the tangent plane
(Sherman-Morrison gives it in closed form; the slip / tau term, tau = STICK_RELAXATION, lets a
stuck contact shed the tiny slip it stuck at), saturated at mu |F_b|. Modes switch at located
guard crossings (:mod:`.hybrid_rk4`):

- contact starts when the tip reaches the ball's radius and ends when eq. (20) would pull,
  min(delta, delta + d_b/k_b delta_dot) crossing zero;
- slipping turns to sticking when the slip speed falls to
  :data:`~turtle_kick.model.robot.contact.STICK_SLIP_SPEED` (where the friction law already holds
  the slip, so the force is continuous; measured along the slip's direction at the step's
  start, so a step that overshoots zero is caught too), sticking to slipping when the stick
  force would exceed mu |F_b|; while friction is stopping a slip, a step lasts at most
  SLIP_STEP_FRACTION of the time the slip needs to stop, so that no step jumps across the stop
  (the reversal of the friction there is no guard);
- the plunger stops dead on its end stop at the full stroke (an inelastic rubber stop), and the
  capacitor stays at 0 V once drained (the free-wheeling diode).

A shot is finished when the ball is free and can never be touched again (the plunger is on its
stop, or the ball flies away beyond the reach of the tip's remaining arc), or when nothing
moves and no current flows (duty 0 gives no kick: the ball simply stays). q0 is the ball's
state when it last left the tip. Neglected, as in the paper: the ball handler during the shot
(its conclusions name this a likely model error) except for ``BallHandler.side_push``, a
sideways velocity it adds to a released ball (0 by default), and gravity and the floor during the
few
milliseconds of contact (the weight's impulse m g t_c ~ 0.04 N s against ~5 N s of kick; the
tip meets the ball at or below its centre, so it never presses it into the floor). Only the
tip touches the ball (eq. 20's point contact: lever body and plunger are taken to clear it).
The lever moves in the plane y = 0; an off-centre ball (offset y) is hit off its centre line.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from turtle_kick.model.robot import contact as contact_law
from turtle_kick.model.robot import hybrid_rk4, Robot
from turtle_kick.model.robot import lever as lever_model
from turtle_kick.model.robot import solenoid as solenoid_model
from turtle_kick.model.robot.contact import STICK_SLIP_SPEED
from turtle_kick.model.robot.handling import nominal_ball_position

#: RK4 step [s] during contact (contact half-period ~8 ms); halving it changes q0 by less than
#: 1e-4 relative (see the tests). Without contact the flow is slower (coil L/R = 2 ms), so the
#: step is FREE_STEPS times longer there; the located guards still catch the first contact.
STEP = 4e-4
FREE_STEPS = 2
#: Time constant [s] with which a stuck contact's residual slip (at most STICK_SLIP_SPEED)
#: decays; a model constant, independent of the step.
STICK_RELAXATION = 5e-4
#: Latest time [s] a shot is integrated to; a shot still going then is reported incomplete.
HORIZON = 0.1

N_STATE = 13
BALL = slice(0, 9)
STROKE, STROKE_RATE, FLUX, VOLTAGE = 9, 10, 11, 12
CONTACT, STICKING, STOPPED, EMPTY = range(4)
# Guards: contact starts or ends, a slip sticks, a stick slips, plunger on its stop, empty.
GUARD_CONTACT, GUARD_STICK, GUARD_SLIP, GUARD_STOP, GUARD_EMPTY = range(5)
# Rows of the aux values: the guards (as start values), the slip and its direction (while
# slipping), the stick margin, the step, whether finished.
AUX_GUARDS, AUX_SLIP, AUX_SLIP_DIRECTION, AUX_MARGIN, AUX_STEP, AUX_FINISHED = (
    slice(0, 5), slice(5, 8), slice(8, 11), 11, 12, 13)
#: While friction is stopping a slip, a step lasts at most this fraction of the time the slip
#: needs to stop, so that no step jumps across the stop (where the friction reverses).
SLIP_STEP_FRACTION = 0.9


@dataclass(frozen=True)
class Shot:
    """
    Outcome of a batch of shots, each array with the inputs' broadcast shape in front.

    ``ball_state`` (..., 9) is q0: the ball's state when it last left the tip, or at the end if
    it never did. ``release_time`` [s] is that instant after the trigger (nan if never touched),
    ``contact_time`` [s] the total time in contact, ``energy_drawn`` [J] what the capacitor gave
    until the end, ``complete`` whether the shot ended before :data:`HORIZON`.
    """

    ball_state: np.ndarray
    release_time: np.ndarray
    contact_time: np.ndarray
    energy_drawn: np.ndarray
    complete: np.ndarray

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.ball_state[..., 3:6], axis=-1)

    @property
    def launch_angle(self) -> np.ndarray:
        """Elevation of the ball's velocity above the floor [rad] (0 when it does not move)."""
        v = self.ball_state[..., 3:6]
        return np.arctan2(v[..., 2], np.hypot(v[..., 0], v[..., 1]))


def kick(robot: Robot, duty_cycle, lever_angle, ball_offset_x=0.0, ball_offset_y=0.0,
         capacitor_voltage=None, *, step: float = STEP, horizon: float = HORIZON) -> Shot:
    """
    Simulate shots for the inputs (scalars or arrays that broadcast together).

    ``capacitor_voltage`` defaults to the solenoid's nominal voltage. Raises ValueError for
    inputs outside ``robot.inputs``.
    """
    if capacitor_voltage is None:
        capacitor_voltage = robot.solenoid.nominal_voltage
    inputs = {'duty_cycle': duty_cycle, 'lever_angle': lever_angle,
              'ball_offset_x': ball_offset_x, 'ball_offset_y': ball_offset_y,
              'capacitor_voltage': capacitor_voltage}
    robot.inputs.check(**inputs)
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in inputs.values()))
    shape = arrays[0].shape
    y0, modes, params = _initial_conditions(robot, *(a.ravel() for a in arrays))
    system = _ShotSystem(robot, params, step)
    if np.any(system.rates(y0, modes, params)[1][GUARD_CONTACT] < 0):
        raise ValueError('the lever tip starts inside the ball: check the lever geometry')
    y, modes, _ = hybrid_rk4.integrate(system, y0, modes, params, horizon)
    released = (modes[CONTACT] == 0) & np.isfinite(system.release_time)
    ball = np.where(released, system.release_state, y[BALL]).T
    ball[released, 4] += robot.handler.side_push
    drawn = robot.solenoid.stored_energy(y0[VOLTAGE]) - robot.solenoid.stored_energy(y[VOLTAGE])
    complete = system.finished(system.rates(y, modes, params)[1])
    return Shot(ball.reshape(shape + (9,)), system.release_time.reshape(shape),
                system.contact_time.reshape(shape), drawn.reshape(shape),
                complete.reshape(shape))


def _initial_conditions(robot: Robot, duty, angle, offset_x, offset_y, voltage):
    """State, modes and parameters (duty, hinge 2, tip at full stroke) at the trigger (k,)."""
    count = duty.size
    hinge_x, hinge_z = lever_model.hinge_position(robot.lever, angle)
    last = lever_model.kinematics(robot.lever, robot.lever.stroke, 0.0, hinge_x, hinge_z)
    nominal = nominal_ball_position(robot.handler, robot.ball.radius)
    y0 = np.zeros((N_STATE, count))
    y0[0], y0[1], y0[2] = nominal[0] + offset_x, nominal[1] + offset_y, robot.ball.radius
    y0[VOLTAGE] = voltage
    modes = np.zeros((4, count))
    modes[EMPTY] = voltage <= 0
    return y0, modes, np.stack([duty, hinge_x, hinge_z, last.tip_x, last.tip_z])


class _ShotSystem:
    """
    The shot as a :class:`~turtle_kick.model.robot.hybrid_rk4.HybridSystem`; records releases.

    Its rates and aux values come from :func:`_rates`, which also evaluates the guards, the
    step and the end test, so that one shot runs on plain floats throughout.
    """

    def __init__(self, robot: Robot, params, step: float):
        count = params.shape[1]
        self.robot = robot
        self.params = params
        self.contact_step = step
        self.stiffness = robot.contact.pin_stiffness
        self.damping = robot.contact.pin_damping(robot.ball.mass)
        self.inertia = robot.ball.inertia
        self.ball_mobility = 1 / robot.ball.mass + robot.ball.radius ** 2 / self.inertia
        self.release_state = np.full((9, count), np.nan)
        self.release_time = np.full(count, np.nan)
        self.contact_time = np.zeros(count)

    def rates(self, y, modes, params):
        return self._evaluate(y, modes, params, True)

    def derivatives(self, y, modes, params):
        return self._evaluate(y, modes, params, False)[0]

    def _evaluate(self, y, modes, params, with_aux):
        if y.shape[1] == 1:  # one shot: plain floats are ~10x faster than numpy scalars
            rates, aux = _rates(self, y[:, 0].tolist(), modes[:, 0].tolist(),
                                params[:, 0].tolist(), math, with_aux)
            return np.array(rates)[:, None], np.array(aux)[:, None] if with_aux else None
        rates, aux = _rates(self, y, modes, params, np, with_aux)
        return np.array(rates), np.array(aux) if with_aux else None

    def step(self, modes, aux):
        return aux[AUX_STEP]

    def guards(self, aux0, aux1, modes):
        # The slip guard's end value is the slip along its direction at the step's start, so
        # that a step overshooting zero slip counts as a crossing.
        end = aux1[AUX_GUARDS].copy()
        direction = aux0[AUX_SLIP_DIRECTION]
        end[GUARD_STICK] = np.where(modes[CONTACT] > modes[STICKING], np.einsum(
            'ij,ij->j', direction, aux1[AUX_SLIP]) - STICK_SLIP_SPEED, end[GUARD_STICK])
        return aux0[AUX_GUARDS], end

    def switch(self, guard, y, modes, aux, t, ids):
        if guard == GUARD_CONTACT:
            leaving = modes[CONTACT] == 1
            self._release(leaving, y, modes, t, ids)
            modes[CONTACT] = np.where(leaving, 0.0, 1.0)
        elif guard == GUARD_STICK:
            # Stuck if the stick force fits within mu |F_b|; else it slips on.
            modes[STICKING] = aux[AUX_MARGIN] >= 0
        elif guard == GUARD_SLIP:
            modes[STICKING] = 0
        elif guard == GUARD_STOP:
            modes[STOPPED] = 1
            y[STROKE], y[STROKE_RATE] = self.robot.lever.stroke, 0.0
            # The tip stops dead: the contact slips, and ends if it now pulls.
            modes[STICKING] = 0
            aux = self.rates(y, modes, self.params[:, ids])[1]
            self._release((modes[CONTACT] == 1) & (aux[GUARD_CONTACT] <= 0),
                          y, modes, t, ids)
        else:
            modes[EMPTY] = 1
            y[VOLTAGE] = 0.0

    def _release(self, rows, y, modes, t, ids):
        """Let the ball leave the tip: record q0 and its time, end the contact."""
        self.release_state[:, ids[rows]] = y[BALL][:, rows]
        self.release_time[ids[rows]] = t[rows]
        modes[CONTACT] = np.where(rows, 0.0, modes[CONTACT])
        modes[STICKING] = np.where(rows, 0.0, modes[STICKING])

    def advance(self, dt, modes, ids):
        self.contact_time[ids] += dt * modes[CONTACT]

    def finished(self, aux):
        return aux[AUX_FINISHED] > 0


def _rates(system: _ShotSystem, y, modes, params, xp, with_aux: bool):
    """
    Time derivatives of the state and (``with_aux``) the aux values, component-wise.

    Works on floats (``xp`` = math) and on (k,) arrays (``xp`` = numpy) alike. The aux values
    are, by rows: the five guards as start values (1 where a guard does not apply), the slip
    (3) and its direction while slipping (3), the stick margin mu |F_b| - |F_stick|, the RK4
    step to take next, and whether the shot is finished.
    """
    robot = system.robot
    ball, lever = robot.ball, robot.lever
    mass, radius = ball.mass, ball.radius
    x, yb, z, vx, vy, vz, wx, wy, wz, stroke, rate, flux, voltage = y
    in_contact, sticking, stopped, empty = modes
    duty, hinge_x, hinge_z, last_x, last_z = params
    free = 1 - stopped

    _, coil_force, flux_rate, voltage_rate = solenoid_model.coil(
        robot.solenoid, flux, voltage, stroke, duty, empty, xp)
    kin = lever_model.kinematics(lever, stroke, rate, hinge_x, hinge_z)
    plunger_mass = lever_model.generalized_mass(lever, kin)
    tip_vx, tip_vz = kin.jac_x * kin.swing_rate, kin.jac_z * kin.swing_rate

    # Eq. (20): indentation and normal force along n_hat (tip -> ball centre).
    nx, ny, nz = x - kin.tip_x, yb, z - kin.tip_z
    distance = (nx * nx + ny * ny + nz * nz) ** 0.5
    hx, hy, hz = nx / distance, ny / distance, nz / distance
    rvx, rvy, rvz = vx - tip_vx, vy, vz - tip_vz              # ball centre relative to tip
    closing = rvx * hx + rvy * hy + rvz * hz                   # d|n_b|/dt = -delta_dot
    indentation = radius - distance
    push = contact_law.normal_force(indentation, -closing, system.stiffness, system.damping)
    normal = in_contact * _positive(push)

    touching = in_contact if xp is math else np.any(in_contact)
    if touching:
        friction, slip, margin, slowing = _friction(
            system, kin, plunger_mass, free, coil_force, rate, normal, sticking,
            (hx, hy, hz), (rvx, rvy, rvz), (wx, wy, wz), distance, closing, with_aux)
    else:
        friction = slip = (0.0 * x, 0.0 * x, 0.0 * x)
        margin = slowing = 0.0 * x
    fx, fy, fz = friction

    # Ball: force and the friction's torque (-R n_hat) x F_f; lever: the reaction.
    force_x, force_y, force_z = normal * hx + fx, normal * hy + fy, normal * hz + fz
    stroke_accel = free * lever_model.stroke_acceleration(
        lever, kin, rate, coil_force, -force_x, -force_z, plunger_mass)
    spin_rate = -radius / system.inertia
    rates = (vx, vy, vz, force_x / mass, force_y / mass, force_z / mass,
             spin_rate * (hy * fz - hz * fy), spin_rate * (hz * fx - hx * fz),
             spin_rate * (hx * fy - hy * fx), free * rate, stroke_accel, flux_rate, voltage_rate)
    if not with_aux:
        return rates, None

    def only(active, value):
        return active * value + (1 - active)

    overlap = _smaller(indentation, push / system.stiffness)
    sx, sy, sz = slip
    speed = (sx * sx + sy * sy + sz * sz) ** 0.5
    slipping = in_contact * (1 - sticking)
    guards = ((2 * in_contact - 1) * overlap,
              only(slipping, speed - STICK_SLIP_SPEED),
              only(in_contact * sticking, margin),
              only(free, lever.stroke - stroke),
              only(1 - empty, voltage))
    # While friction stops a slip, step at most SLIP_STEP_FRACTION of the time it needs (near
    # STICK_SLIP_SPEED: of the time to remove that much slip).
    stopping = slipping * _positive(slowing) * _smaller(1.0, speed / STICK_SLIP_SPEED)
    contact_step = system.contact_step / (
        1 + system.contact_step * stopping / SLIP_STEP_FRACTION)
    step = in_contact * contact_step + (1 - in_contact) * FREE_STEPS * system.contact_step
    # Finished: no contact, and the tip is on its stop, or nothing moves or is driven, or the
    # ball has escaped: the tip's remaining arc lies within |T - T_end| of its end point T_end
    # (an arc under half a turn), so a ball farther than R_b + |T - T_end| from T_end and
    # flying straight away from it is never touched again.
    dx, dz = x - last_x, z - last_z
    reach = radius + ((kin.tip_x - last_x) ** 2 + (kin.tip_z - last_z) ** 2) ** 0.5
    escaped = (dx * dx + yb * yb + dz * dz > reach * reach) * (dx * vx + yb * vy + dz * vz > 0)
    at_rest = (rate == 0) * (flux == 0) * (duty * voltage == 0)
    done = (1 - in_contact) * (1 - (1 - stopped) * (1 - at_rest) * (1 - escaped))
    unit = slipping / (speed + 1e-300)
    return rates, (*guards, sx, sy, sz, unit * sx, unit * sy, unit * sz, margin, step, done)


def _positive(value):
    """max(value, 0) for a number or an array."""
    return 0.5 * (value + abs(value))


def _smaller(a, b):
    """min(a, b) for numbers or arrays."""
    return 0.5 * (a + b - abs(a - b))


def _friction(system, kin, plunger_mass, free, coil_force, rate, normal, sticking, unit,
              relative, spin, distance, closing, with_aux):
    """
    Eq. (21) with stick and slip: friction on the ball, slip, stick margin, slowing rate.

    ``unit`` is n_hat, ``relative`` the ball centre's velocity relative to the tip, ``spin``
    the ball's. The slip rate without friction is b = P a_rel - n_hat_dot (v_rel . n_hat); the
    stick force -(c P + beta p p^T)^+ (b + slip / tau), p = P j, by Sherman-Morrison on the
    tangent plane, where the slip / tau term relaxes a stuck contact's residual slip.
    ``margin`` is mu |F_b| - |F_stick| (>= 0: sticking is possible), ``slowing``
    -(slip . d slip/dt) / |slip|^2 [1/s], how fast friction stops the slip (both None unless
    ``with_aux``).
    """
    robot = system.robot
    ball, lever = robot.ball, robot.lever
    mass, radius = ball.mass, ball.radius
    hx, hy, hz = unit
    rvx, rvy, rvz = relative
    wx, wy, wz = spin

    # Slip of the ball's surface under the tip: v_b + w x (-R n_hat) - v_t, tangential part.
    sx = rvx - radius * (wy * hz - wz * hy)
    sy = rvy - radius * (wz * hx - wx * hz)
    sz = rvz - radius * (wx * hy - wy * hx)
    slip_normal = sx * hx + sy * hy + sz * hz
    sx, sy, sz = sx - slip_normal * hx, sy - slip_normal * hy, sz - slip_normal * hz

    stroke_free = free * lever_model.stroke_acceleration(
        lever, kin, rate, coil_force, -normal * hx, -normal * hz, plunger_mass)
    tip_ax, tip_az = lever_model.tip_acceleration(lever, kin, rate, stroke_free)
    dhx, dhy, dhz = ((rvx - closing * hx) / distance, (rvy - closing * hy) / distance,
                     (rvz - closing * hz) / distance)
    ax = normal * hx / mass - tip_ax - radius * (wy * dhz - wz * dhy)
    ay = normal * hy / mass - radius * (wz * dhx - wx * dhz)
    az = normal * hz / mass - tip_az - radius * (wx * dhy - wy * dhx)
    a_normal = ax * hx + ay * hy + az * hz
    bx = ax - a_normal * hx - dhx * slip_normal + sx / STICK_RELAXATION
    by = ay - a_normal * hy - dhy * slip_normal + sy / STICK_RELAXATION
    bz = az - a_normal * hz - dhz * slip_normal + sz / STICK_RELAXATION

    ball_mobility = system.ball_mobility
    lever_mobility = free * kin.g * kin.g / plunger_mass
    j_normal = kin.jac_x * hx + kin.jac_z * hz
    px, py, pz = kin.jac_x - j_normal * hx, -j_normal * hy, kin.jac_z - j_normal * hz
    share = lever_mobility * (px * bx + py * by + pz * bz) / (
        ball_mobility + lever_mobility * (px * px + py * py + pz * pz))
    stick = (-(bx - share * px) / ball_mobility, -(by - share * py) / ball_mobility,
             -(bz - share * pz) / ball_mobility)
    capacity = robot.contact.friction * normal
    fx, fy, fz = contact_law.coulomb_friction((sx, sy, sz), stick, capacity, sticking)
    if not with_aux:
        return (fx, fy, fz), (sx, sy, sz), None, None
    margin = capacity - (stick[0] ** 2 + stick[1] ** 2 + stick[2] ** 2) ** 0.5

    fp = px * fx + py * fy + pz * fz
    rate_x = bx - sx / STICK_RELAXATION + ball_mobility * fx + lever_mobility * px * fp
    rate_y = by - sy / STICK_RELAXATION + ball_mobility * fy + lever_mobility * py * fp
    rate_z = bz - sz / STICK_RELAXATION + ball_mobility * fz + lever_mobility * pz * fp
    slowing = -(sx * rate_x + sy * rate_y + sz * rate_z) / (sx * sx + sy * sy + sz * sz + 1e-300)
    return (fx, fy, fz), (sx, sy, sz), margin, slowing
