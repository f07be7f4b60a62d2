"""The robot's planar motion and the ground-frame launch (model/robot/motion.py, doc/moving.md)."""
from hypothesis import given, settings, strategies as st
import numpy as np
from scipy.integrate import solve_ivp
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.robot.motion import (
    launch_state,
    launch_state_from_origin,
    predict_pose,
    predict_pose_one,
    relative_point,
    relative_pose,
    to_robot_frame,
    to_world_frame,
    world_velocity,
)


def test_launch_state_by_hand_translation_and_rotation():
    """A robot at (1, 2) facing +y (yaw pi/2), driving forward at 2 m/s, turning at 1 rad/s."""
    # The kick in base_link: ball 0.2 m ahead of the centre, 0.1 m up, 8 m/s forward, 3 up,
    # back spin -20 rad/s about y.
    kick = np.array([0.2, 0.0, 0.1, 8.0, 0.0, 3.0, 0.0, -20.0, 0.0])
    pose, twist = np.array([1.0, 2.0, np.pi / 2]), np.array([2.0, 0.0, 1.0])
    q = launch_state(kick, pose, world_velocity(pose, twist), twist[2])
    # Turned by pi/2: the ball sits at (1, 2.2), flies +y at 8 + 2 (the robot's own forward
    # velocity, which is +y in the world); omega z x r = 1 * z x (0, 0.2) = (-0.2, 0); spin
    # -20 about y becomes +20 about x, and the robot's yaw rate adds 1 about z.
    expected = [1.0, 2.2, 0.1, -0.2, 10.0, 3.0, 20.0, 0.0, 1.0]
    np.testing.assert_allclose(q, expected, atol=1e-12)


def test_launch_state_at_rest_is_the_kick_turned_and_placed():
    rng = np.random.default_rng(1)
    kick, pose = rng.normal(size=(5, 9)), rng.normal(size=(5, 3))
    q = launch_state(kick, pose, np.zeros(2), 0.0)
    expected = rotate(kick, pose[:, 2:3])
    expected[:, 0:2] += pose[:, 0:2]
    np.testing.assert_allclose(q, expected, atol=1e-14)
    at_origin = launch_state(kick, np.zeros(3), np.zeros(2), 0.0)
    np.testing.assert_array_equal(at_origin, kick)                    # exactly


@settings(max_examples=200, deadline=None)
@given(kick=st.lists(st.floats(-30.0, 30.0), min_size=9, max_size=9),
       twist=st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
def test_the_float_launch_from_the_origin_is_launch_state(kick, twist):
    """The moving planner's float twin equals launch_state with the pose zero, bit for bit."""
    expected = launch_state(kick, np.zeros(3), twist[:2], twist[2])
    np.testing.assert_array_equal(launch_state_from_origin(kick, twist), expected)


def test_launch_state_is_frame_independent():
    """Launching in the world equals launching in a fixed frame and moving the state there."""
    rng = np.random.default_rng(2)
    kick, pose, twist = rng.normal(size=9), rng.normal(size=3), rng.normal(size=3)
    frame = rng.normal(size=3)
    world = launch_state(kick, pose, world_velocity(pose, twist), twist[2])
    local_pose = relative_pose(frame, pose)
    local = launch_state(kick, local_pose, world_velocity(local_pose, twist), twist[2])
    back = launch_state(local, frame, np.zeros(2), 0.0)
    np.testing.assert_allclose(back, world, atol=1e-12)


def test_predict_pose_by_hand():
    # A quarter circle: 1 m/s forward, pi/2 rad/s for 1 s from the origin: radius 2/pi.
    radius = 2 / np.pi
    np.testing.assert_allclose(predict_pose([0, 0, 0], [1.0, 0.0, np.pi / 2], 1.0),
                               [radius, radius, np.pi / 2], atol=1e-15)
    # Straight sideways from (1, 1) facing -x: left in base_link is -y in the world.
    np.testing.assert_allclose(predict_pose([1, 1, np.pi], [0.0, 2.0, 0.0], 0.5),
                               [1.0, 0.0, np.pi], atol=1e-15)


def test_predict_pose_is_continuous_as_omega_goes_to_zero():
    pose, dt = np.array([0.3, -0.2, 0.7]), 0.8
    straight = predict_pose(pose, [2.0, -1.0, 0.0], dt)
    for omega in (1e-3, 1e-6, 1e-9, 1e-12, 1e-300):
        turning = predict_pose(pose, [2.0, -1.0, omega], dt)
        # First order: the arc bends by about |v| dt * omega dt / 2.
        assert np.max(np.abs(turning - straight)) <= 2.0 * omega * dt * dt + 1e-15
    np.testing.assert_allclose(straight[:2], pose[:2] + dt * world_velocity(pose, [2, -1, 0]),
                               atol=1e-15)


def test_predict_pose_batches_and_composes():
    rng = np.random.default_rng(3)
    pose, twist = rng.normal(size=(4, 1, 3)), rng.normal(size=(1, 6, 3))
    dt = rng.uniform(0, 1, (4, 6))
    out = predict_pose(pose, twist, dt)
    assert out.shape == (4, 6, 3)
    # Constant twist: a flow, so dt1 then dt2 is dt1 + dt2.
    twice = predict_pose(predict_pose(pose, twist, dt), twist, dt)
    np.testing.assert_allclose(twice, predict_pose(pose, twist, 2 * dt), atol=1e-12)
    np.testing.assert_array_equal(predict_pose(pose, np.zeros(3), dt)[..., :],
                                  np.broadcast_to(pose, (4, 6, 3)))


@settings(max_examples=60, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-6, 6), st.floats(-np.pi, np.pi),
       st.floats(0.0, 2.0))
def test_exact_arc_equals_numerical_integration(vx, vy, omega, yaw, dt):
    """d(x, y)/dt = R(yaw) v, d yaw/dt = omega, integrated by RK45 at a tight tolerance."""
    def rates(_, p):
        c, s = np.cos(p[2]), np.sin(p[2])
        return [c * vx - s * vy, s * vx + c * vy, omega]

    start = [0.4, -1.1, yaw]
    numeric = solve_ivp(rates, (0.0, dt), start, rtol=1e-11, atol=1e-12).y[:, -1]
    np.testing.assert_allclose(predict_pose(start, [vx, vy, omega], dt), numeric, atol=1e-8)


def test_frames_round_trip():
    rng = np.random.default_rng(4)
    points, pose = rng.normal(size=(7, 3)), rng.normal(size=3)
    np.testing.assert_allclose(to_robot_frame(to_world_frame(points, pose), pose), points,
                               atol=1e-14)
    np.testing.assert_array_equal(relative_pose(pose, pose), np.zeros(3))
    other = rng.normal(size=3)
    # A point in the base_link of one pose, seen from another, through the relative pose.
    np.testing.assert_allclose(to_robot_frame(to_world_frame(points, other), pose),
                               to_world_frame(points, relative_pose(pose, other)), atol=1e-14)


_NUMBER = st.floats(-10, 10)


@settings(max_examples=200, deadline=None)
@given(st.tuples(_NUMBER, _NUMBER, st.floats(-7, 7)), st.tuples(_NUMBER, _NUMBER, _NUMBER),
       st.sampled_from([0.0, 1e-9, 0.05, 0.25, 1.0, -1e-9, -0.05, -0.5]))
def test_the_float_pose_prediction_is_predict_pose(pose, twist, dt):
    """predict_pose_one (the moving planner's, in floats) equals predict_pose to 1e-15 (scaled)."""
    found = predict_pose_one(pose, twist, dt)
    expected = predict_pose(np.array(pose), np.array(twist), dt)
    scale = 1.0 + np.abs(pose).max() + abs(dt) * np.abs(twist).max()
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-15 * scale)
    assert all(type(v) is float for v in found)


def test_the_float_pose_prediction_of_a_robot_at_rest_is_its_pose_exactly():
    pose = (1.3, -0.7, 2.9)
    assert predict_pose_one(pose, (0.0, 0.0, 0.0), 0.4) == pose


@settings(max_examples=200, deadline=None)
@given(st.tuples(_NUMBER, _NUMBER, _NUMBER), st.tuples(_NUMBER, _NUMBER, st.floats(-7, 7)),
       st.tuples(_NUMBER, _NUMBER, st.floats(-7, 7)))
def test_the_float_relative_point_is_to_robot_frame_of_relative_pose(point, reference, pose):
    found = relative_point(point, reference, pose)
    expected = to_robot_frame(np.array(point), relative_pose(np.array(reference), np.array(pose)))
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-13)
    assert relative_point(point, reference, reference) == point      # exactly, at rest
