"""kicker_sim's simulated robot: lever lag, recharge, spread, coil step, kick, motion (no ROS)."""
import math

import numpy as np
import pytest
from turtle_kick.app.simulated_robot import RobotErrors, RobotMotion, SimulatedRobot
from turtle_kick.files.robot_config import load_robot
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.robot.kicker import kick
from turtle_kick.model.robot.motion import launch_state, predict_pose, world_velocity

DUTY = 0.6


@pytest.fixture(scope='module')
def robot():
    return load_robot('robot.yaml', 'ball_paper.yaml')


def test_the_lever_lags_to_its_command_plus_its_error(robot):
    sim = SimulatedRobot(robot, RobotErrors(lever_time_constant=0.05, lever_error=-0.03), 0.0)
    sim.command_lever(0.5, 0.0)
    goal = 0.5 - 0.03
    assert sim.lever_reading(0.05) == pytest.approx(goal * (1 - math.exp(-1)), rel=1e-12)
    assert sim.lever_reading(1.0) == pytest.approx(goal, abs=1e-8)
    sim.command_lever(10.0, 1.0)                    # beyond the range: clipped
    assert sim.lever_reading(5.0) == pytest.approx(robot.inputs.lever_angle[1] - 0.03)


def test_the_capacitor_recharges_after_a_kick(robot):
    sim = SimulatedRobot(robot, RobotErrors(capacitor_voltage_error=-0.05,
                                            recharge_time_constant=0.5), 0.0)
    charged = robot.solenoid.nominal_voltage * 0.95
    assert sim.capacitor_voltage(0.0) == pytest.approx(charged)
    shot = sim.kick(DUTY, 1.0)
    assert shot.voltage == pytest.approx(charged)
    assert sim.capacitor_voltage(1.0) == 0.0
    assert sim.capacitor_voltage(1.5) == pytest.approx(charged * (1 - math.exp(-1)), rel=1e-12)
    assert sim.capacitor_voltage(10.0) == pytest.approx(charged)


def charge_levels(robot, seed, lever_samples):
    """Return the charge level after each of 3 kicks, with lever_samples noisy readings before."""
    sim = SimulatedRobot(robot, RobotErrors(capacitor_spread=0.02, lever_noise=0.001,
                                            potentiometer_noise=0.01, seed=seed), 0.0)
    levels, now = [sim.charged], 0.0
    for samples in lever_samples:
        for _ in range(samples):
            now += 0.005
            sim.lever_reading(now)
            sim.potentiometer_readings()
        now += 1.0
        sim.kick(DUTY, now)
        levels.append(sim.charged)
    return levels


def test_the_seeded_spread_repeats_and_does_not_depend_on_timing(robot):
    levels = charge_levels(robot, 7, (0, 0, 0))
    assert charge_levels(robot, 7, (13, 200, 1)) == levels
    assert len(set(levels)) == 4 and charge_levels(robot, 8, (0, 0, 0)) != levels
    spread = np.array(levels) / robot.solenoid.nominal_voltage - 1
    assert np.all(np.abs(spread) < 0.1)


def test_the_noise_streams_are_per_source(robot):
    errors = RobotErrors(lever_noise=0.001, potentiometer_noise=0.01, seed=3)
    quiet, busy = SimulatedRobot(robot, errors, 0.0), SimulatedRobot(robot, errors, 0.0)
    for _ in range(5):
        busy.potentiometer_readings()
    assert [quiet.lever_reading(0.1 * i) for i in range(5)] == [
        busy.lever_reading(0.1 * i) for i in range(5)]


def test_the_coil_steps_from_its_shot_on_and_drifts_per_shot(robot):
    sim = SimulatedRobot(robot, RobotErrors(coil_step=-0.1, coil_step_shot=3,
                                            coil_drift=-0.001), 0.0)
    factors = []
    for shot in range(4):
        factors.append(sim.coil_factor())
        sim.kick(DUTY, 10.0 * (shot + 1))
    assert factors == pytest.approx([1.0, 0.999, 0.998 * 0.9, 0.997 * 0.9], rel=1e-12)


def test_the_kick_is_the_model_s_turned_by_the_aim_yaw_once(robot):
    errors = RobotErrors(lever_time_constant=0.0, ball_offset_x=0.01, coil_step=-0.1,
                         coil_step_shot=1)
    sim = SimulatedRobot(robot, errors, 0.0)
    sim.command_lever(0.3, 0.0)
    sim.aim_yaw = 0.1
    shot = sim.kick(DUTY, 1.0)
    voltage = robot.solenoid.nominal_voltage
    expected = kick(robot, DUTY, 0.3, 0.01, 0.0, voltage * 0.9)
    np.testing.assert_allclose(shot.ball_state, rotate(expected.ball_state, 0.1), atol=1e-12)
    assert (shot.lever_angle, shot.voltage, shot.aim_yaw) == (0.3, voltage, 0.1)
    assert sim.aim_yaw == 0.0 and sim.kicks == 1


def test_a_ball_offset_the_handler_cannot_hold_is_refused(robot):
    with pytest.raises(ValueError):
        SimulatedRobot(robot, RobotErrors(ball_offset_x=1.0), 0.0)


# -- the robot's motion (doc/moving.md) -----------------------------------------------------------
def test_a_constant_twist_moves_the_robot_as_the_planner_predicts_it():
    """Consistency: the simulated robot's pose is the planner's predict_pose, exactly."""
    twist = (2.0, -0.5, 1.5)
    motion = RobotMotion(twist, 3.0, 6.0, 0.0)
    for now in (0.013, 0.2, 0.75):                  # in any steps: the same arc
        motion.advance(now)
    assert np.allclose(motion.pose, predict_pose(np.zeros(3), twist, 0.75), atol=1e-12)
    assert np.allclose(motion.pose_at(1.0), predict_pose(np.zeros(3), twist, 1.0), atol=1e-12)


def test_the_twist_follows_its_command_within_the_acceleration_limits():
    motion = RobotMotion((0.0, 0.0, 0.0), 3.0, 6.0, 0.0)
    motion.command_twist((3.0, 4.0, -12.0), 0.0)
    pose, twist = motion.state(0.5)                 # |dv| = 1.5 m/s, 3 rad/s after 0.5 s
    assert twist == pytest.approx([0.9, 1.2, -3.0], abs=1e-9)
    _, twist = motion.state(2.5)
    assert twist == pytest.approx([3.0, 4.0, -12.0], abs=1e-12)


def test_a_robot_braking_in_a_straight_line_stops_after_v_squared_over_2a():
    """The closed form of a constant deceleration (the ramp's mean twist is exact for it)."""
    motion = RobotMotion((2.0, 0.0, 0.0), 4.0, 6.0, 0.0)
    motion.command_twist((0.0, 0.0, 0.0), 0.0)
    pose, twist = motion.state(3.0)
    assert twist.tolist() == [0.0, 0.0, 0.0]
    assert pose == pytest.approx([2.0 ** 2 / (2 * 4.0), 0.0, 0.0], abs=1e-12)


def test_the_ball_is_launched_from_the_moving_robot():
    motion = RobotMotion((1.0, 0.0, 2.0), 3.0, 6.0, 0.0)
    q = np.array([0.2, 0.0, 0.1, 8.0, 0.0, 2.0, 0.0, -30.0, 0.0])
    pose, twist = motion.state(0.4)
    launched = motion.launch(q, 0.4)
    expected = launch_state(q, pose, world_velocity(pose, twist), 2.0)
    assert launched.tolist() == expected.tolist()
    assert motion.to_world([[1.0, 0.0, 0.5]], 0.4)[0] == pytest.approx(
        [*(pose[:2] + [np.cos(pose[2]), np.sin(pose[2])]), 0.5])
