"""
The planner's last word before a fire: the same sensor checks in every mode.

Pure planner tests (no ROS): a shot planned with fresh sensors must not be fired on readings
that went stale or say "no ball" since, whether the duty cycle is re-solved (``compensate``)
or not; the lever-settled window is kept by time, so a fast lever sensor and a long settle
time still settle; a recharging capacitor is "not ready yet", not "out of reach".
"""
import numpy as np
import pytest
from turtle_kick.app.planner import (
    CAPACITOR_CHARGING,
    NO_BALL,
    OK,
    OUT_OF_REACH,
    Planner,
    PlannerSettings,
    STALE_SENSORS,
)
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.robot.handling import potentiometers_from_offset, volts_from_angles

NOW = 50.0
TARGET = (4.5, 0.0, 1.008)


@pytest.fixture(scope='module')
def shipped():
    return load_checked_map()


def planner_with_a_plan(shipped, compensate: bool):
    """Return a planner fed fresh sensors at NOW, its plan for TARGET and the volts."""
    static_map, robot = shipped
    planner = Planner(static_map, robot, settings=PlannerSettings(compensate=compensate))
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, (0.0, 0.0))
    planner.set_potentiometers(float(volts[0]), float(volts[1]), NOW)
    planner.set_capacitor_voltage(400.0, NOW)
    plan = planner.plan(TARGET, 0, NOW)
    assert plan.status == OK, plan.reason
    return planner, plan, volts


def settle_lever(planner, angle, until, rate=200.0, duration=0.2):
    for stamp in np.arange(until - duration, until + 1e-9, 1.0 / rate):
        planner.set_lever_angle(angle, stamp)


@pytest.mark.parametrize('compensate', [True, False])
def test_a_fire_on_stale_potentiometers_is_refused_naming_the_sensor_and_its_age(
        shipped, compensate):
    planner, plan, _ = planner_with_a_plan(shipped, compensate)
    later = NOW + 0.55            # the potentiometers stopped; the lever settled since
    planner.set_capacitor_voltage(400.0, later)
    settle_lever(planner, plan.lever_angle, later)
    refused = planner.refine(plan, later)
    assert refused.status == STALE_SENSORS
    assert 'potentiometer' in refused.reason and '0.55 s old' in refused.reason
    assert refused.duty_cycle is None


@pytest.mark.parametrize('compensate', [True, False])
def test_a_fire_with_no_ball_in_the_handler_is_refused(shipped, compensate):
    planner, plan, _ = planner_with_a_plan(shipped, compensate)
    handler = shipped[1].handler
    hanging = (handler.angle_range[0] + handler.no_ball_angle) / 2
    later = NOW + 0.1
    planner.set_potentiometers(*(float(v) for v in volts_from_angles(handler, hanging, hanging)),
                               later)
    planner.set_capacitor_voltage(400.0, later)
    settle_lever(planner, plan.lever_angle, later)
    assert planner.refine(plan, later).status == NO_BALL


@pytest.mark.parametrize('compensate', [True, False])
def test_a_fire_with_fresh_sensors_goes_ahead_in_both_modes(shipped, compensate):
    planner, plan, volts = planner_with_a_plan(shipped, compensate)
    later = NOW + 0.3
    planner.set_potentiometers(float(volts[0]), float(volts[1]), later)
    planner.set_capacitor_voltage(400.0, later)
    settle_lever(planner, plan.lever_angle, later)
    fired = planner.refine(plan, later)
    assert fired.status == OK, fired.reason
    if not compensate:                      # the paper's way: the first step's duty cycle
        assert fired.duty_cycle == plan.duty_cycle


def test_a_silent_lever_is_stale_sensors_naming_the_lever(shipped):
    planner, plan, volts = planner_with_a_plan(shipped, True)
    settle_lever(planner, plan.lever_angle, NOW)
    later = NOW + 0.4
    planner.set_potentiometers(float(volts[0]), float(volts[1]), later)
    planner.set_capacitor_voltage(400.0, later)
    problem = planner.sensor_problem(plan.target, plan.bounces, later)
    assert problem.status == STALE_SENSORS and 'lever angle' in problem.reason
    assert '0.40 s old' in problem.reason


def test_the_lever_settles_at_2000_hz_with_a_settle_time_of_1_5_s(shipped):
    static_map, robot = shipped
    planner = Planner(static_map, robot, settings=PlannerSettings(settle_time=1.5))
    settle_lever(planner, 0.3, NOW, rate=2000.0, duration=1.6)
    assert planner.lever_settled(NOW)
    planner.set_lever_angle(0.31, NOW + 0.001)           # and still notices a jump
    assert not planner.lever_settled(NOW + 0.001)


def test_a_clock_that_goes_back_starts_the_lever_history_afresh(shipped):
    """A restarted simulation or bag: the readings of the old clock neither count nor pile up."""
    static_map, robot = shipped
    planner = Planner(static_map, robot)
    settle_lever(planner, 0.3, NOW + 100.0)              # the old clock, 100 s ahead
    settle_lever(planner, 0.2, NOW, duration=2.0)        # 200 Hz
    assert planner.lever_settled(NOW)
    kept = len(planner._lever_history)
    assert kept <= 2 + 200 * planner.settings.settle_time   # one settle time, not 2 s
    planner.set_lever_angle(0.25, NOW + 0.001)           # and still notices a jump
    assert not planner.lever_settled(NOW + 0.001)


def test_a_recharging_capacitor_is_not_ready_yet_and_an_overcharged_one_out_of_reach(shipped):
    planner, _, _ = planner_with_a_plan(shipped, True)
    low, high = planner.static_map.lower[4], planner.static_map.upper[4]
    planner.set_capacitor_voltage(low / 2, NOW)
    charging = planner.plan(TARGET, 0, NOW)
    assert charging.status == CAPACITOR_CHARGING and 'recharging' in charging.reason
    planner.set_capacitor_voltage(high + 10.0, NOW)
    assert planner.plan(TARGET, 0, NOW).status == OUT_OF_REACH
