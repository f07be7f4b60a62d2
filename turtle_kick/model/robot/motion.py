"""
The robot's own planar motion, and what it adds to the ball it kicks (doc/moving.md).

Frames (REP 103/105): ``base_link`` is the robot, x forward, y left, z up, its origin the
robot's centre on the floor; ``odom`` is world-fixed with z up, its floor the field. A pose is
(x, y, yaw) of ``base_link`` in ``odom``; a twist (v_x, v_y, omega) is the robot's velocity in
``base_link`` and its yaw rate, as nav_msgs/Odometry carries them. Both are (..., 3) arrays that
broadcast together; heights are the same in both frames (the robot drives on the floor).

* :func:`predict_pose` - the pose after dt under a constant twist, integrated exactly: the arc
  of radius |v|/omega, continuous into the straight line as omega -> 0;
  :func:`predict_pose_one` the same for one pose, in floats.
* :func:`launch_state` - the ball's initial state in the world frame from the kick's in the
  robot frame: the robot carries the ball with its own velocity and turns it with its yaw
  rate (rigid-body kinematics of the ball at the moment it leaves the handler);
  :func:`launch_state_from_origin` the same for one kick from a robot at the origin, in floats.
* :func:`to_robot_frame` / :func:`to_world_frame` - points between the two frames, and
  :func:`relative_pose` - one pose in the base_link of another (exactly zero when they agree,
  so that a robot at rest sees its target exactly where it was given); :func:`relative_point`
  a point of one base_link in another's, for one point in floats.

The planner (:mod:`turtle_kick.app.moving_shot`) flies the ball in the fire frame (base_link at
the fire, pose zero); a simulated world launches it in odom: the kicker's q0 at the pose turned
by the aim yaw, with ``world_velocity`` of the twist before the turn (the robot's velocity in the
world does not turn with its heading).
"""
from __future__ import annotations

import math

import numpy as np
from turtle_kick.model.map.inversion import rotate


def _rotated_xy(x, y, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return c * x - s * y, s * x + c * y


def predict_pose(pose, twist, dt) -> np.ndarray:
    """
    Return the pose (..., 3) after ``dt`` [s] of a constant ``twist`` from ``pose``.

    With theta = omega dt, the displacement in the starting base_link is the integral of
    R(omega s) v over [0, dt] = dt [[S, -C], [C, S]] v, S = sin(theta)/theta,
    C = (1 - cos theta)/theta = (theta/2) (sin(theta/2)/(theta/2))^2: both without a branch,
    S -> 1 and C -> theta/2 as omega -> 0 (the straight line dt v). The yaw is not wrapped.
    """
    pose, twist = np.asarray(pose, dtype=float), np.asarray(twist, dtype=float)
    dt = np.asarray(dt, dtype=float)
    theta = twist[..., 2] * dt
    s = np.sinc(theta / np.pi)
    c = 0.5 * theta * np.sinc(theta / (2 * np.pi)) ** 2
    vx, vy = twist[..., 0], twist[..., 1]
    dx, dy = _rotated_xy(dt * (s * vx - c * vy), dt * (c * vx + s * vy), pose[..., 2])
    return np.stack(np.broadcast_arrays(pose[..., 0] + dx, pose[..., 1] + dy,
                                        pose[..., 2] + theta), -1)


def predict_pose_one(pose, twist, dt: float) -> tuple[float, float, float]:
    """
    Return :func:`predict_pose` of one pose and twist (3 floats each), in floats.

    The same S and C (their limits 1 and 0 at theta = 0, exactly), without numpy's ~35 us a
    call: the moving planner's, twice a step (equal to :func:`predict_pose` to 1e-15, tested).
    """
    x, y, yaw = map(float, pose)
    vx, vy, omega = map(float, twist)
    theta = omega * dt
    half = 0.5 * theta
    s = math.sin(theta) / theta if theta else 1.0
    c = half * (math.sin(half) / half) ** 2 if half else 0.0
    ax, ay = dt * (s * vx - c * vy), dt * (c * vx + s * vy)
    cos, sin = math.cos(yaw), math.sin(yaw)
    return x + cos * ax - sin * ay, y + sin * ax + cos * ay, yaw + theta


def world_velocity(pose, twist) -> np.ndarray:
    """Return the robot's linear velocity (..., 2) in the world from a twist in base_link."""
    pose, twist = np.asarray(pose, dtype=float), np.asarray(twist, dtype=float)
    return np.stack(_rotated_xy(twist[..., 0], twist[..., 1], pose[..., 2]), -1)


def launch_state(kick_state, pose, velocity, yaw_rate) -> np.ndarray:
    """
    Return the ball's initial state (..., 9) in the world from the kick's in the robot frame.

    ``kick_state`` (..., 9): q0 in base_link at the fire (the static map's or the kicker's,
    relative to the robot); ``pose`` (..., 3) that base_link in the world; ``velocity``
    (..., 2) the robot's linear velocity in the world; ``yaw_rate`` (...) omega. With r the
    ball's position from the robot centre and R = R(yaw):

        p = p_robot + R r,   v = R v_kick + v_robot + omega z x (R r),   w = R w_kick + omega z

    (omega z x R r = R (omega z x r): the cross product with z commutes with the turn).
    """
    q = np.array(kick_state, dtype=float)
    pose, velocity = np.asarray(pose, dtype=float), np.asarray(velocity, dtype=float)
    omega = np.asarray(yaw_rate, dtype=float)
    q, pose, velocity, omega = _broadcast(q, pose, velocity, omega)
    q[..., 3] -= omega * q[..., 1]
    q[..., 4] += omega * q[..., 0]
    q[..., 8] += omega
    q = rotate(q, pose[..., 2, None])
    q[..., 0] += pose[..., 0]
    q[..., 1] += pose[..., 1]
    q[..., 3] += velocity[..., 0]
    q[..., 4] += velocity[..., 1]
    return q


def launch_state_from_origin(kick_state, twist) -> tuple[float, ...]:
    """
    Return :func:`launch_state` of one kick (9 floats) from a robot at the origin of the frame.

    The robot's pose is zero and its velocity its twist (v_x, v_y, omega): the moving planner's
    fire frame. In floats, for its loop (equal to :func:`launch_state` bit for bit, tested).
    """
    x, y, z, vx, vy, vz, wx, wy, wz = map(float, kick_state)
    speed_x, speed_y, omega = map(float, twist)
    return (x, y, z, vx - omega * y + speed_x, vy + omega * x + speed_y, vz, wx, wy, wz + omega)


def _broadcast(q, pose, velocity, omega):
    """Return the four inputs broadcast to one batch shape, q a writable copy."""
    shape = np.broadcast_shapes(q.shape[:-1], pose.shape[:-1], velocity.shape[:-1], omega.shape)
    return (np.array(np.broadcast_to(q, shape + (9,))), np.broadcast_to(pose, shape + (3,)),
            np.broadcast_to(velocity, shape + (2,)), np.broadcast_to(omega, shape))


def to_robot_frame(points, pose) -> np.ndarray:
    """Return world points (..., 3) in the base_link of ``pose`` (..., 3): R^T (p - p_robot)."""
    points, pose = np.asarray(points, dtype=float), np.asarray(pose, dtype=float)
    x, y = _rotated_xy(points[..., 0] - pose[..., 0], points[..., 1] - pose[..., 1],
                       -pose[..., 2])
    return np.stack(np.broadcast_arrays(x, y, points[..., 2]), -1)


def relative_pose(reference, pose) -> np.ndarray:
    """Return ``pose`` (..., 3) in the base_link of ``reference`` (..., 3): zero if they agree."""
    reference, pose = np.asarray(reference, dtype=float), np.asarray(pose, dtype=float)
    x, y = _rotated_xy(pose[..., 0] - reference[..., 0], pose[..., 1] - reference[..., 1],
                       -reference[..., 2])
    return np.stack(np.broadcast_arrays(x, y, pose[..., 2] - reference[..., 2]), -1)


def relative_point(point, reference, pose) -> tuple[float, float, float]:
    """
    Return ``point`` of the base_link of ``reference`` in the base_link of ``pose`` (3 floats).

    ``to_robot_frame(point, relative_pose(reference, pose))`` for one of each, in floats
    (equal to 1e-13 m for points and poses within 10 m, tested): the point itself, exactly,
    where the two poses agree.
    """
    x, y, z = map(float, point)
    rx, ry, ryaw = map(float, reference)
    px, py, pyaw = map(float, pose)
    cos, sin = math.cos(-ryaw), math.sin(-ryaw)
    ex, ey = px - rx, py - ry
    dx, dy, yaw = cos * ex - sin * ey, sin * ex + cos * ey, pyaw - ryaw
    cos, sin = math.cos(-yaw), math.sin(-yaw)
    qx, qy = x - dx, y - dy
    return cos * qx - sin * qy, sin * qx + cos * qy, z


def to_world_frame(points, pose) -> np.ndarray:
    """Return points (..., 3) in the base_link of ``pose`` in the world: p_robot + R p."""
    points, pose = np.asarray(points, dtype=float), np.asarray(pose, dtype=float)
    x, y = _rotated_xy(points[..., 0], points[..., 1], pose[..., 2])
    return np.stack(np.broadcast_arrays(x + pose[..., 0], y + pose[..., 1], points[..., 2]), -1)
