"""
Ball handler: potentiometers -> lever angles -> ball position, and back (section III-A, app. B).

Two levers carry a wheel each. Lever ``k`` turns about a horizontal hinge at ``h_k``; seen from
above it points forward and inward at 30 degrees to the forward axis (paper: "under an angle of
30 degrees with the y-direction", its y being our x). Its angle ``gamma`` is the elevation of the
hinge -> wheel-centre line above the horizontal plane (what the inclinometer of appendix B
measures), so the wheel centre is

    r_w = h + l_a (cos(gamma) u + sin(gamma) z_hat),   u = (cos 30deg, -+sin 30deg, 0)

(left lever at y > 0 points towards -y). The ball touches both wheels and the floor, all taken
as rigid spheres (section III-A), so its centre solves eq. (18), written correctly as

    |r_b - r_w,l|^2 = (R_b + R_w)^2,   |r_b - r_w,r|^2 = (R_b + R_w)^2,   r_b,z = R_b

(the paper squares one side only): the two spheres of radius R_b + R_w cut the plane z = R_b in
two circles, whose intersection in front of the robot is the ball. The potentiometers are linear,
``gamma = gain * volts + offset`` per lever, fitted from (volts, inclinometer angle) pairs with at
least two points per lever as appendix B does. Index 0 of every pair is the left lever, 1 the
right one. All functions broadcast over leading batch dimensions.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

LEVERS = ('left', 'right')


class HandlerError(ValueError):
    """The potentiometers or lever angles do not describe a ball held by the handler."""


@dataclass(frozen=True)
class BallHandler:
    """
    Geometry and potentiometer calibration of the two handler levers.

    ``hinge`` is the left hinge (x, y, z) [m]; the right one is its mirror image in the x-z
    plane. ``angle_range`` is the calibrated (mechanical) lever angle range [rad]; a lever at or
    below ``no_ball_angle`` hangs free, i.e. holds no ball. ``retracted_angle`` is the angle both
    levers show when a centred ball is fully retracted: that ball position is the nominal one the
    kicker's ball offsets are measured from. ``gain``/``offset`` are the (left, right)
    calibrations ``gamma = gain * volts + offset`` [rad/V, rad]. ``side_push`` [m/s] is the
    sideways velocity (+ = left) the handler wheels give a kicked ball as it leaves them
    (unequal wheel grip or speed); 0 = none, the paper's assumption.
    """

    hinge: tuple[float, float, float] = (0.106, 0.12, 0.25)
    yaw: float = math.radians(30.0)
    arm_length: float = 0.15
    wheel_radius: float = 0.04
    angle_range: tuple[float, float] = (-0.45, 0.25)
    no_ball_angle: float = -0.40
    retracted_angle: float = 0.0
    gain: tuple[float, float] = (0.26, -0.24)
    offset: tuple[float, float] = (-0.60, 0.35)
    side_push: float = 0.0

    def __post_init__(self):
        low, high = self.angle_range
        if not low < self.no_ball_angle < self.retracted_angle < high:
            raise ValueError('need angle_range[0] < no_ball_angle < retracted_angle < '
                             'angle_range[1]')
        if not (self.arm_length > 0 and self.wheel_radius > 0 and self.hinge[1] > 0):
            raise ValueError('arm_length, wheel_radius and the left hinge y must be > 0')
        if any(g == 0 for g in self.gain):
            raise ValueError('potentiometer gains must be non-zero')

    def volt_range(self, lever: int) -> tuple[float, float]:
        """Return the potentiometer voltages [V] of ``lever`` that map into ``angle_range``."""
        ends = [(a - self.offset[lever]) / self.gain[lever] for a in self.angle_range]
        return min(ends), max(ends)


def _side(lever: int) -> float:
    return 1.0 if lever == 0 else -1.0


def wheel_centre(handler: BallHandler, lever: int, angle) -> np.ndarray:
    """Wheel centre (..., 3) [m] of ``lever`` (0 left, 1 right) at elevation ``angle`` [rad]."""
    side = _side(lever)
    angle = np.asarray(angle, dtype=float)
    reach = handler.arm_length * np.cos(angle)
    hx, hy, hz = handler.hinge
    return np.stack([hx + reach * math.cos(handler.yaw),
                     np.broadcast_to(side * (hy - reach * math.sin(handler.yaw)), angle.shape),
                     hz + handler.arm_length * np.sin(angle)], axis=-1)


def ball_position(handler: BallHandler, radius: float, left_angle, right_angle) -> np.ndarray:
    """
    Ball centre (..., 3) from the two lever angles [rad]: eq. (18), corrected.

    Raises :class:`HandlerError` when a lever is outside its calibrated range, holds no ball,
    or the two spheres do not meet on the plane z = R_b.
    """
    angles = np.broadcast_arrays(np.asarray(left_angle, float), np.asarray(right_angle, float))
    for lever, angle in enumerate(angles):
        _check_angle(handler, lever, angle)
    reach = radius + handler.wheel_radius
    centres, radii = [], []
    for lever, angle in enumerate(angles):
        centre = wheel_centre(handler, lever, angle)
        squared = reach ** 2 - (centre[..., 2] - radius) ** 2
        if np.any(squared <= 0):
            raise HandlerError(f'the {LEVERS[lever]} wheel is too high to touch a ball on the '
                               f'floor')
        centres.append(centre[..., :2])
        radii.append(np.sqrt(squared))
    between = centres[1] - centres[0]
    distance = np.linalg.norm(between, axis=-1)
    if np.any(distance > radii[0] + radii[1]) or np.any(distance < abs(radii[0] - radii[1])):
        raise HandlerError('the wheel spheres do not meet on the floor plane: the lever angles '
                           'do not describe one ball')
    along = (radii[0] ** 2 - radii[1] ** 2 + distance ** 2) / (2 * distance)
    half_chord = np.sqrt(np.maximum(radii[0] ** 2 - along ** 2, 0.0))
    unit = between / distance[..., None]
    normal = np.stack([-unit[..., 1], unit[..., 0]], axis=-1)
    normal = np.where(normal[..., :1] < 0, -normal, normal)  # the solution in front (+x)
    xy = centres[0] + along[..., None] * unit + half_chord[..., None] * normal
    return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), radius)], axis=-1)


def lever_angle(handler: BallHandler, radius: float, lever: int, ball_xy) -> np.ndarray:
    """
    Angle [rad] at which ``lever``'s wheel touches a floor ball at ``ball_xy`` (..., 2).

    With q = r_b - h, eq. (18) for one lever reads a cos(gamma) + b sin(gamma) = c with
    a = q . u, b = q_z, c = (|q|^2 + l_a^2 - (R_b + R_w)^2) / (2 l_a); of its two roots the wheel
    rests on the ball at the upper one, gamma = atan2(b, a) + acos(c / sqrt(a^2 + b^2)).
    """
    ball_xy = np.asarray(ball_xy, dtype=float)
    side = _side(lever)
    hx, hy, hz = handler.hinge
    qx, qy, qz = ball_xy[..., 0] - hx, ball_xy[..., 1] - side * hy, radius - hz
    a = qx * math.cos(handler.yaw) - side * qy * math.sin(handler.yaw)
    b = np.full_like(a, qz)
    c = (qx ** 2 + qy ** 2 + qz ** 2 + handler.arm_length ** 2
         - (radius + handler.wheel_radius) ** 2) / (2 * handler.arm_length)
    ratio = c / np.hypot(a, b)
    if np.any(np.abs(ratio) > 1):
        raise HandlerError(f'the {LEVERS[lever]} wheel cannot reach a ball at that position')
    angle = np.arctan2(b, a) + np.arccos(ratio)
    _check_angle(handler, lever, angle)
    return angle


def nominal_ball_position(handler: BallHandler, radius: float) -> np.ndarray:
    """Centre (3,) of a centred, fully retracted ball (both levers at ``retracted_angle``)."""
    return ball_position(handler, radius, handler.retracted_angle, handler.retracted_angle)


def angles_from_volts(handler: BallHandler, left_volts, right_volts) -> tuple[np.ndarray, ...]:
    """Lever angles [rad] from the potentiometer voltages [V] (the linear calibration)."""
    return tuple(handler.gain[lever] * np.asarray(volts, float) + handler.offset[lever]
                 for lever, volts in enumerate((left_volts, right_volts)))


def volts_from_angles(handler: BallHandler, left_angle, right_angle) -> tuple[np.ndarray, ...]:
    """Potentiometer voltages [V] for the lever angles [rad] (inverse of the calibration)."""
    return tuple((np.asarray(angle, float) - handler.offset[lever]) / handler.gain[lever]
                 for lever, angle in enumerate((left_angle, right_angle)))


def ball_from_potentiometers(handler: BallHandler, radius: float, left_volts, right_volts
                             ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """Ball centre (..., 3) and the two lever angles from the potentiometer voltages."""
    for lever, volts in enumerate((left_volts, right_volts)):
        low, high = handler.volt_range(lever)
        bad = np.asarray(volts, float)
        if np.any(~np.isfinite(bad)) or np.any((bad < low) | (bad > high)):
            shown = bad[~((bad >= low) & (bad <= high))].ravel()[0]
            raise HandlerError(f'{LEVERS[lever]} potentiometer {shown:g} V is outside its '
                               f'calibrated range [{low:.3f}, {high:.3f}] V')
    angles = angles_from_volts(handler, left_volts, right_volts)
    return ball_position(handler, radius, *angles), angles


def ball_from_potentiometers_one(handler: BallHandler, radius: float, left_volts: float,
                                 right_volts: float) -> tuple[float, float, float]:
    """
    Return :func:`ball_from_potentiometers`'s ball centre for one reading, in plain floats.

    The planner's call on every new reading (~10 us instead of ~110 us); the same numbers and
    HandlerErrors as the batch code (tested equal).
    """
    readings = (float(left_volts), float(right_volts))
    for lever, volts in enumerate(readings):                 # the batch code's order of checks
        volt_low, volt_high = handler.volt_range(lever)
        if not volt_low <= volts <= volt_high:
            raise HandlerError(f'{LEVERS[lever]} potentiometer {volts:g} V is outside its '
                               f'calibrated range [{volt_low:.3f}, {volt_high:.3f}] V')
    angles = [handler.gain[lever] * volts + handler.offset[lever]
              for lever, volts in enumerate(readings)]
    low, high = handler.angle_range
    for lever, angle in enumerate(angles):
        if not low <= angle <= high or angle <= handler.no_ball_angle:
            _check_angle(handler, lever, np.float64(angle))      # raises the batch code's error
    centres, radii = [], []
    reach = radius + handler.wheel_radius
    hx, hy, hz = handler.hinge
    for lever, angle in enumerate(angles):
        arm = handler.arm_length * math.cos(angle)
        centre = (hx + arm * math.cos(handler.yaw),
                  _side(lever) * (hy - arm * math.sin(handler.yaw)))
        squared = reach ** 2 - (hz + handler.arm_length * math.sin(angle) - radius) ** 2
        if squared <= 0:
            raise HandlerError(f'the {LEVERS[lever]} wheel is too high to touch a ball on the '
                               f'floor')
        centres.append(centre)
        radii.append(math.sqrt(squared))
    (x0, y0), (x1, y1) = centres
    dx, dy = x1 - x0, y1 - y0
    distance = math.hypot(dx, dy)
    if distance > radii[0] + radii[1] or distance < abs(radii[0] - radii[1]):
        raise HandlerError('the wheel spheres do not meet on the floor plane: the lever angles '
                           'do not describe one ball')
    along = (radii[0] ** 2 - radii[1] ** 2 + distance ** 2) / (2 * distance)
    half_chord = math.sqrt(max(radii[0] ** 2 - along ** 2, 0.0))
    ux, uy = dx / distance, dy / distance
    nx, ny = (uy, -ux) if -uy < 0 else (-uy, ux)            # the solution in front (+x)
    return (x0 + along * ux + half_chord * nx, y0 + along * uy + half_chord * ny, radius)


def potentiometers_from_offset(handler: BallHandler, radius: float, offset_xy
                               ) -> tuple[np.ndarray, ...]:
    """
    Return the (left, right) potentiometer voltages a ball at ``offset_xy`` produces.

    ``offset_xy`` (..., 2) is from the nominal position. This is the forward direction, for the
    simulator.
    """
    ball_xy = nominal_ball_position(handler, radius)[:2] + np.asarray(offset_xy, float)
    angles = [lever_angle(handler, radius, lever, ball_xy) for lever in range(2)]
    return volts_from_angles(handler, *angles)


def fit_calibration(volts, angles) -> tuple[float, float]:
    """
    Least-squares ``(gain, offset)`` of ``angle = gain * volts + offset`` for one lever.

    Needs at least two measurements at different voltages (appendix B).
    """
    volts = np.asarray(volts, dtype=float).ravel()
    angles = np.asarray(angles, dtype=float).ravel()
    if volts.shape != angles.shape:
        raise ValueError(f'{volts.size} voltages but {angles.size} angles')
    if not (np.all(np.isfinite(volts)) and np.all(np.isfinite(angles))):
        raise ValueError('calibration points must be finite numbers')
    if np.unique(volts).size < 2:
        raise ValueError('a lever calibration needs at least two points at different voltages')
    gain, offset = np.polyfit(volts, angles, 1)
    return float(gain), float(offset)


def _check_angle(handler: BallHandler, lever: int, angle: np.ndarray) -> None:
    low, high = handler.angle_range
    if np.any(~np.isfinite(angle)) or np.any((angle < low) | (angle > high)):
        raise HandlerError(f'{LEVERS[lever]} lever angle outside its calibrated range '
                           f'[{low:g}, {high:g}] rad')
    if np.any(angle <= handler.no_ball_angle):
        raise HandlerError(f'no ball: the {LEVERS[lever]} lever hangs at its lowest position '
                           f'(<= {handler.no_ball_angle:g} rad)')
