"""
Shooting on the move (app/moving_shot.py, doc/moving.md): the guards, the limits and the accuracy.

The accuracy check is a consistency check, world = model: the world fires the planner's commands
through the full interaction model (:func:`~turtle_kick.model.robot.kicker.kick`, kicker_sim's
chain), adds the robot's motion to the ball's launch
(:func:`~turtle_kick.model.robot.motion.launch_state`) and flies the ball with the ball model
the planner's map was built for (airless, and in air); only the kicker differs from the map.
"""
from dataclasses import replace

import numpy as np
import pytest
from turtle_kick.app.moving_shot import (
    BASE_LINK,
    drift_at,
    MotionSettings,
    MovingPlanner,
    ODOM,
)
from turtle_kick.app.planner import INVALID_TARGET, OK, OUT_OF_REACH, Planner, STALE_SENSORS
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.geometry import closest_approach
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.kicker import kick
from turtle_kick.model.robot.motion import (
    launch_state,
    predict_pose,
    to_robot_frame,
    to_world_frame,
    world_velocity,
)

PAPER_TARGETS = [(d, 0.0, h) for d in (3.5, 4.5, 5.5, 6.5) for h in (0.551, 1.008, 1.510)]
#: One-bounce targets (demo/experiment.py's and test_planner's).
BOUNCE_TARGETS = [(5.0, 0.0, 0.4), (5.0, 0.0, 0.5), (6.0, 0.0, 0.4), (6.0, 0.0, 0.5),
                  (6.5, 0.3, 0.5)]
#: Twists (v_x, v_y in base_link [m/s], omega [rad/s]): straight 1-3 m/s forward, sideways
#: and diagonal, turning on the spot and on arcs at up to 2 rad/s.
MOTIONS = {'forward 1 m/s': (1.0, 0.0, 0.0), 'forward 3 m/s': (3.0, 0.0, 0.0),
           'sideways 3 m/s': (0.0, 3.0, 0.0), 'diagonal 3 m/s': (2.12, -2.12, 0.0),
           'turning 2 rad/s': (0.0, 0.0, 2.0), 'arc 2 m/s, -2 rad/s': (2.0, 0.0, -2.0),
           'diagonal 3 m/s, 2 rad/s': (2.12, 2.12, 2.0)}
OFFSET = (0.01, 0.0)
FIRE_DELAY = 0.2      # s: the plan's expected time to the fire
LATE = 0.05           # s: the fire comes this much later than expected (straight shots)


@pytest.fixture(scope='module')
def airless():
    """Load the shipped map with the paper's ball (no air, concrete)."""
    return load_checked_map(ball_file='ball_paper.yaml')


@pytest.fixture(scope='module')
def in_air():
    """Load the shipped map with the shipped ball: real air on FIFA turf."""
    return load_checked_map()


def moving_planner(shipped, compensate=True, **settings):
    static_map, robot = shipped
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, OFFSET)
    planner.set_potentiometers(float(volts[0]), float(volts[1]), 0.0)
    return MovingPlanner(planner, MotionSettings(fire_delay=FIRE_DELAY,
                                                 compensate_motion=compensate, **settings))


def set_sensors(planner, now, lever):
    """Fresh potentiometers at ``now`` and a lever settled at ``lever``."""
    volts = potentiometers_from_offset(planner.robot.handler, planner.robot.ball.radius, OFFSET)
    planner.set_potentiometers(float(volts[0]), float(volts[1]), now)
    for stamp in np.linspace(now - 0.1, now, 11):
        planner.set_lever_angle(lever, stamp)


def world_miss(robot, fired, pose, twist, target_world):
    """
    Fire ``fired`` from the robot at ``pose`` (world) moving with ``twist``; the world's miss.

    As kicker_sim: the kicker's q0 at the true lever angle, the robot turned by the aim yaw
    (its world velocity unchanged), the ball launched from the moving robot and flown; the
    miss is the distance from the target where the ball crosses the vertical plate through
    it, facing the robot at the fire.
    """
    shot = kick(robot, fired.duty_cycle, fired.lever_angle, *OFFSET)
    aimed = np.asarray(pose, dtype=float) + [0.0, 0.0, fired.aim_yaw]
    q0 = launch_state(shot.ball_state, aimed, world_velocity(pose, twist), twist[2])
    target = np.asarray(target_world, dtype=float)
    normal = np.array([target[0] - pose[0], target[1] - pose[1], 0.0])
    _, state = ball_path(q0, robot.ball).plane_crossing(target, normal)
    return float(np.linalg.norm(state[:3] - target))


def closed_loop(shipped, target, bounces, twist, compensate=True, late=LATE, lever_error=0.0):
    """
    Plan at t = 0 for a base_link target from a robot at the origin, fire at the delay + late.

    The lever settles ``lever_error`` [rad] off its command.

    Returns (miss [m] or None, the refined MovingPlan).
    """
    moving = moving_planner(shipped, compensate)
    twist = np.asarray(twist, dtype=float)
    moving.set_odometry(np.zeros(3), twist, 0.0)
    plan = moving.plan(target, bounces, 0.0)
    if not plan.reachable:
        return None, plan
    fire = FIRE_DELAY + late
    pose = predict_pose(np.zeros(3), twist, fire)
    set_sensors(moving.planner, fire, plan.shot.lever_angle + lever_error)
    # The last odometry, 10 ms old.
    moving.set_odometry(predict_pose(np.zeros(3), twist, fire - 0.01), twist, fire - 0.01)
    fired = moving.refine(plan, fire)
    if not fired.reachable:
        return None, fired
    return world_miss(shipped[1], fired.shot, pose, twist, target), fired


# -- the limits ----------------------------------------------------------------------------------
def assert_same_plan(ours, theirs):
    assert ours.status == theirs.status == OK, (ours.reason, theirs.reason)
    for name in ('lever_angle', 'duty_cycle', 'aim_yaw', 'time_of_arrival'):
        np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name), rtol=0,
                                   atol=1e-12, err_msg=name)
    np.testing.assert_allclose(ours.ball_state, theirs.ball_state, rtol=0, atol=1e-12)


@pytest.mark.parametrize('target, bounces', [(t, 0) for t in PAPER_TARGETS[::3]]
                         + [((5.0, 0.0, 0.4), 1)])
@pytest.mark.parametrize('pose', [(0.0, 0.0, 0.0), (3.0, -2.0, 1.0)])
def test_a_robot_at_rest_gives_exactly_the_standing_plan(airless, target, bounces, pose):
    moving, standing = moving_planner(airless), moving_planner(airless).planner
    moving.set_odometry(pose, (0.0, 0.0, 0.0), 0.0)
    ours, theirs = moving.plan(target, bounces, 0.0), standing.plan(target, bounces, 0.0)
    assert_same_plan(ours.shot, theirs)
    np.testing.assert_array_equal(ours.launch_state, ours.shot.ball_state)   # nothing added
    for planner in (moving.planner, standing):
        set_sensors(planner, 0.1, theirs.lever_angle + 0.01)    # re-solved for another lever
    moving.set_odometry(pose, (0.0, 0.0, 0.0), 0.05)
    fired, standing_fired = moving.refine(ours, 0.1), standing.refine(theirs, 0.1)
    assert_same_plan(fired.shot, standing_fired)
    assert fired.shot.duty_cycle != ours.shot.duty_cycle


def test_a_world_target_at_rest_is_the_standing_plan_of_that_point(airless):
    moving, standing = moving_planner(airless), moving_planner(airless).planner
    pose = np.array([1.0, 2.0, 0.5])
    moving.set_odometry(pose, np.zeros(3), 0.0)
    world = np.array([4.0, 6.0, 1.0])
    ours = moving.plan(world, 0, 0.0, frame=ODOM).shot
    theirs = standing.plan(to_robot_frame(world, pose), 0, 0.0)
    assert ours.status == OK
    np.testing.assert_array_equal(ours.ball_state, theirs.ball_state)


def test_a_robot_that_stops_halfway_behaves_as_a_standing_one(airless):
    """Planned at 2 m/s, 1 rad/s; by the fire it has stopped: the fire is the standing one's."""
    moving = moving_planner(airless)
    twist = np.array([2.0, 0.0, 1.0])
    moving.set_odometry(np.zeros(3), twist, 0.0)
    target = (5.5, 0.0, 1.008)
    plan = moving.plan(target, 0, 0.0)
    assert plan.reachable and plan.launch_state[3] > plan.shot.ball_state[3] + 1.9
    stop = predict_pose(np.zeros(3), twist, 0.1)                # where it stopped
    set_sensors(moving.planner, FIRE_DELAY, plan.shot.lever_angle)
    moving.set_odometry(stop, np.zeros(3), FIRE_DELAY - 0.01)
    fired = moving.refine(plan, FIRE_DELAY)
    assert fired.reachable, fired.reason
    # The standing planner's second step, for the target where the stopped robot sees it.
    local = tuple(to_robot_frame(target, stop).tolist())
    standing = moving.planner.refine(replace(plan.shot, target=local), FIRE_DELAY)
    np.testing.assert_array_equal(fired.launch_state, fired.shot.ball_state)  # nothing added
    np.testing.assert_allclose(fired.shot.target, local, atol=1e-12)
    np.testing.assert_allclose(fired.shot.duty_cycle, standing.duty_cycle, atol=2e-4)
    np.testing.assert_allclose(fired.shot.aim_yaw, standing.aim_yaw, atol=1e-4)
    assert world_miss(airless[1], fired.shot, stop, np.zeros(3), target) < 0.01


def test_a_world_target_is_hit_from_a_moving_robot(airless):
    moving = moving_planner(airless)
    pose, twist = np.array([-1.0, 2.0, -0.4]), np.array([1.5, 1.0, 0.8])
    moving.set_odometry(pose, twist, 0.0)
    world = (3.5, 0.5, 0.8)
    plan = moving.plan(world, 0, 0.0, frame=ODOM)
    assert plan.reachable, plan.reason
    fire = FIRE_DELAY + LATE
    set_sensors(moving.planner, fire, plan.shot.lever_angle)
    moving.set_odometry(predict_pose(pose, twist, fire), twist, fire)
    fired = moving.refine(plan, fire)
    assert fired.reachable and fired.predicted_miss < 5e-3
    assert world_miss(airless[1], fired.shot, predict_pose(pose, twist, fire), twist,
                      world) < 0.03


def test_a_base_link_target_is_where_the_robot_was_at_the_targets_stamp(airless):
    """A target seen 80 ms before the odometry's stamp (a camera's latency), the robot driving."""
    moving = moving_planner(airless)
    twist = np.array([2.0, -1.0, 1.5])
    moving.set_odometry(np.zeros(3), twist, 0.0)
    seen = (4.5, 0.5, 1.0)
    plan = moving.plan(seen, 0, 0.02, stamp=-0.08)
    assert plan.reachable, plan.reason
    world = to_world_frame(seen, predict_pose(np.zeros(3), twist, -0.08))
    fire = 0.02 + FIRE_DELAY
    set_sensors(moving.planner, fire, plan.shot.lever_angle)
    moving.set_odometry(predict_pose(np.zeros(3), twist, fire), twist, fire)
    fired = moving.refine(plan, fire)
    assert fired.reachable, fired.reason
    assert world_miss(airless[1], fired.shot, predict_pose(np.zeros(3), twist, fire), twist,
                      world) < 0.03


# -- the guards ----------------------------------------------------------------------------------
@pytest.mark.parametrize('pose, twist, stamp, status, words', [
    (None, None, 0.0, STALE_SENSORS, 'no odometry'),
    ((np.nan, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, STALE_SENSORS, 'odometry pose is not finite'),
    ((0.0, 0.0, 0.0), (1.0, np.inf, 0.0), 0.0, STALE_SENSORS, 'odometry twist is not finite'),
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.5, STALE_SENSORS, 'odometry reading 0.50 s old'),
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.5, STALE_SENSORS, 'in the future'),
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), np.nan, STALE_SENSORS, 'odometry stamp is not finite'),
    ((0.0, 0.0, 0.0), (6.0, 0.0, 0.0), 0.0, OUT_OF_REACH, 'faster than'),
    ((0.0, 0.0, 0.0), (0.0, 0.0, -7.0), 0.0, OUT_OF_REACH, 'yaw rate'),
])
def test_bad_odometry_refuses_the_plan_naming_it(airless, pose, twist, stamp, status, words):
    moving = moving_planner(airless)
    if pose is not None:
        moving.set_odometry(pose, twist, stamp)
    plan = moving.plan((5.0, 0.0, 1.0), 0, 0.0)
    assert plan.status == status and words in plan.reason, plan.reason
    assert plan.shot.duty_cycle is None and plan.shot.lever_angle is None


def test_stale_odometry_at_the_fire_refuses_it(airless):
    moving = moving_planner(airless)
    moving.set_odometry(np.zeros(3), (1.0, 0.0, 0.0), 0.0)
    plan = moving.plan((5.0, 0.0, 1.0), 0, 0.0)
    assert plan.reachable
    set_sensors(moving.planner, 0.3, plan.shot.lever_angle)    # the kicker's sensors: fresh
    fired = moving.refine(plan, 0.3)
    assert fired.status == STALE_SENSORS and 'odometry reading 0.30 s old' in fired.reason
    assert fired.shot.duty_cycle is None


@pytest.mark.parametrize('target, frame, stamp, status, words', [
    ((5.0, 0.0, 1.0), 'map', None, INVALID_TARGET, "'map'"),
    ((5.0, np.nan, 1.0), BASE_LINK, None, INVALID_TARGET, 'finite'),
    ((5.0, 1.0), ODOM, None, INVALID_TARGET, '3 coordinates'),
    ((5.0, 0.0, 1.0), BASE_LINK, -0.8, STALE_SENSORS, 'target stamped -0.80 s'),
    ((-5.0, 0.0, 1.0), ODOM, None, OUT_OF_REACH, 'behind'),
])
def test_bad_targets_are_refused(airless, target, frame, stamp, status, words):
    moving = moving_planner(airless)
    moving.set_odometry(np.zeros(3), (1.0, 0.0, 0.0), 0.0)
    plan = moving.plan(target, 0, 0.0, frame=frame, stamp=stamp)
    assert plan.status == status and words in plan.reason, plan.reason


# -- the accuracy (world = model) ----------------------------------------------------------------
@pytest.mark.parametrize('motion', MOTIONS)
def test_paper_targets_from_a_moving_robot_within_3_cm(airless, motion):
    """Every one of the paper's 12 targets, the fire 50 ms later than the plan expected."""
    misses = [closed_loop(airless, target, 0, MOTIONS[motion]) for target in PAPER_TARGETS]
    refused = [(t, fired.reason) for t, (miss, fired) in zip(PAPER_TARGETS, misses)
               if miss is None]
    assert not refused
    assert max(miss for miss, _ in misses) < 0.03


@pytest.mark.parametrize('lever_error', [-2.0, 2.0])
def test_a_lever_off_by_two_degrees_on_the_move_is_made_up_at_the_fire(airless, lever_error):
    """Step 2 re-solves for the measured lever angle and the measured pose together."""
    for target in PAPER_TARGETS[::2]:
        miss, fired = closed_loop(airless, target, 0, MOTIONS['diagonal 3 m/s, 2 rad/s'],
                                  lever_error=np.radians(lever_error))
        assert miss is not None, fired.reason
        assert miss < 0.03


@pytest.mark.parametrize('motion', MOTIONS)
def test_targets_in_air_from_a_moving_robot_within_3_cm(in_air, motion):
    for target in PAPER_TARGETS[1::3]:
        miss, fired = closed_loop(in_air, target, 0, MOTIONS[motion])
        assert miss is not None, fired.reason
        assert miss < 0.03


@pytest.mark.parametrize('shipped', ['airless', 'in_air'])
def test_step_2_of_a_straight_shot_flies_through_the_target_at_the_measured_lever(
        shipped, request):
    """
    Step 2 from a moving robot is Newton through T at the lever angle measured at the fire.

    Its launch state, flown by the batch path (:func:`ball_path`, not the planner's floats),
    is on arc 0 at its time of arrival and within 1 mm of the target (the model's own
    consistency); the fire 50 ms late, the lever 1 degree off step 1's command.
    """
    shipped = request.getfixturevalue(shipped)
    twist = np.array(MOTIONS['diagonal 3 m/s, 2 rad/s'])
    for target in PAPER_TARGETS[::2]:
        moving = moving_planner(shipped)
        moving.set_odometry(np.zeros(3), twist, 0.0)
        plan = moving.plan(target, 0, 0.0)
        assert plan.reachable, plan.reason
        fire = FIRE_DELAY + LATE
        measured = plan.shot.lever_angle + np.radians(1.0)
        set_sensors(moving.planner, fire, measured)
        pose = predict_pose(np.zeros(3), twist, fire)
        moving.set_odometry(pose, twist, fire)
        fired = moving.refine(plan, fire)
        assert fired.reachable, fired.reason
        assert fired.shot.lever_angle == pytest.approx(measured, abs=1e-12)
        local = to_robot_frame(target, pose)          # the target in the frame of the fire
        path = ball_path(np.asarray(fired.launch_state), shipped[1].ball)
        t = np.array([fired.time_of_arrival])
        assert path.arc_index(t)[0] == 0
        assert np.linalg.norm(path.state_at(t)[0, 0:3] - local) < 1e-3


@pytest.mark.parametrize('shipped', ['airless', 'in_air'])
def test_step_1_of_a_straight_shot_is_one_standing_plan_and_a_pass_at_its_lever(
        shipped, request):
    """
    Step 1 of a straight shot: one standing plan for T' = T - D(t*), then T at its lever angle.

    The paper's targets from every motion and from a robot backing away at 2.5 m/s. The lever
    angle is that standing plan's, exactly, unless the pass needs more duty than the first
    step's box holds (in air, from the robot backing away: the drift over the longer flight
    carries T' beyond the standing plan's): then the duty cycle sits on that bound and the
    lever is freed. The launched path, flown by the batch path (not the planner's floats), is
    on arc 0 within ``first_step_tolerance`` of T at the answer's time (consistency). Where
    the pass misses, the fixed point takes over: 5 of the 96 shots without air, 2 in air
    (near high targets driving at them at 3 m/s, the farthest highest backing away).
    """
    shipped = request.getfixturevalue(shipped)
    moving = moving_planner(shipped)
    planner, bound = moving.planner, None
    standing_plans = []
    plan_standing = planner.plan

    def counted(*args, **kwargs):
        standing_plans.append(plan_standing(*args, **kwargs))
        return standing_plans[-1]

    planner.plan = counted
    by_the_pass = freed = 0
    for twist in [*MOTIONS.values(), (-2.5, 0.0, 0.0)]:
        for target in PAPER_TARGETS:
            standing_plans.clear()
            moving.set_odometry(np.zeros(3), twist, 0.0)
            plan = moving.plan(target, 0, 0.0)
            assert plan.reachable, plan.reason
            if len(standing_plans) > 1:                  # the fixed point's
                continue
            by_the_pass += 1
            bound = moving.planner._inverter(*planner.measured_state()[:2])._first_step_bounds
            if plan.shot.duty_cycle < bound[1][0]:
                assert plan.shot.lever_angle == standing_plans[0].lever_angle
            else:
                freed += 1
            local = to_robot_frame(target, predict_pose(np.zeros(3), np.array(twist),
                                                        FIRE_DELAY))
            path = ball_path(np.asarray(plan.launch_state), shipped[1].ball)
            t = np.array([plan.time_of_arrival])
            assert path.arc_index(t)[0] == 0
            assert (np.linalg.norm(path.state_at(t)[0, 0:3] - local)
                    < moving.settings.first_step_tolerance)
    assert by_the_pass >= 8 * len(PAPER_TARGETS) - 5
    assert (freed > 0) == shipped[1].ball.in_air


def best_over_the_map(shipped, target, bounces, twist):
    """
    Return how close any input of the map's box comes to ``target`` (F) on arc ``bounces`` [m].

    An independent search: a grid over duty cycle, lever angle and aim yaw of the reduced map
    (the ball offset and the nominal voltage), each state launched from the moving robot and
    flown in closed form, its closest approach to the target on that arc.
    """
    static_map, robot = shipped
    reduced = static_map.reduce(*OFFSET, robot.solenoid.nominal_voltage)
    axes = (np.linspace(reduced.lower[0], reduced.upper[0], 60),
            np.linspace(reduced.lower[1], reduced.upper[1], 40))
    inputs = np.stack(np.meshgrid(*axes, indexing='ij'), -1).reshape(-1, 2)
    bearing = np.arctan2(target[1], target[0])
    yaws = bearing + np.linspace(-0.8, 0.8, 33)
    kicked = rotate(np.broadcast_to(reduced.predict(inputs), (yaws.size, len(inputs), 9)),
                    yaws[:, None, None])
    q0 = launch_state(kicked, np.zeros(3), np.asarray(twist[:2]), twist[2]).reshape(-1, 9)
    path = ball_path(q0, robot.ball)
    t, distance = closest_approach(path, np.asarray(target), max_arcs=bounces + 1)
    return float(np.min(np.where(path.arc_index(t) == bounces, distance, np.inf)))


@pytest.mark.parametrize('motion', MOTIONS)
def test_one_bounce_targets_from_a_moving_robot_within_3_cm(airless, motion):
    """
    Every one-bounce target the planner takes is hit; it refuses only what the map cannot do.

    The fire is on time (bounce shots' second step has little room: the target sits at the
    apex of arc 1). A refused target (at 3 m/s towards it the ball needs a slower, steeper
    kick than the lever allows) must be beyond the reach of every input of the map.
    """
    twist = np.asarray(MOTIONS[motion])
    for target in BOUNCE_TARGETS:
        miss, fired = closed_loop(airless, target, 1, twist, late=0.0)
        if miss is None:
            assert fired.status == OUT_OF_REACH, fired.reason
            local = to_robot_frame(target, predict_pose(np.zeros(3), twist, FIRE_DELAY))
            assert best_over_the_map(airless, local, 1, twist) > 0.02, fired.reason
        else:
            assert miss < 0.03


@pytest.mark.parametrize('motion', ['forward 1 m/s', 'sideways 3 m/s', 'turning 2 rad/s'])
def test_the_standing_plan_misses_from_a_moving_robot(airless, motion):
    """
    The contrast: the standing plan fired from the moving robot misses by decimetres.

    At worst; driving at the target, a ball that flies faster from a robot that came closer
    can happen to cross the plate near the target.
    """
    misses = [closed_loop(airless, target, 0, MOTIONS[motion], compensate=False)[0]
              for target in PAPER_TARGETS]
    assert max(m for m in misses if m is not None) > 0.15


@pytest.mark.parametrize('bounces', [0, 1])
@pytest.mark.parametrize('ball_file, tolerance', [('ball_paper.yaml', 1e-12), ('ball.yaml', 1e-4)])
def test_the_drifts_fast_path_equals_flying_both_paths(ball_file, tolerance, bounces):
    """
    The drift in floats as flying both paths with the batch code, before and after a bounce.

    Before the first bounce D = (v_G - v_S) t without air, the one-arc flight in air; after
    it both paths flown in floats through the bounce (path_state). The positions within
    0.1 mm (0.2 mm after a bounce) and the velocities within ten times that per second of the
    flown paths in air; the paper's parabolas to 1e-12.
    """
    robot = load_checked_map(ball_file=ball_file)[1]
    rng = np.random.default_rng(5 + bounces)
    tolerance *= 1 + bounces * robot.ball.in_air
    # t before bounce 1 (in shares of the airless time to it), or after it, on arc 1 or 2
    window, lowest = ((0.05, 0.8), 1) if bounces == 0 else ((1.05, 2.2), 2)
    arcs = set()
    for _ in range(20):
        kick_state = np.r_[0.2, 0.01, robot.ball.radius, rng.uniform([5, -1, lowest], [10, 1, 5]),
                           rng.uniform(-30, 30, 3)]
        twist = rng.uniform([-3, -3, -2], [3, 3, 2])
        launched = launch_state(kick_state, np.zeros(3), twist[:2], twist[2])
        t = rng.uniform(*window) * 2 * kick_state[5] / robot.ball.gravity
        fast = drift_at(kick_state, launched, t, bounces, robot.ball)
        flown = drift_at(kick_state, launched, t, bounces, robot.ball, fast=False)
        assert fast.arc == flown.arc
        arcs.add(fast.arc)
        for ours, theirs in zip(fast[:2], flown[:2]):                   # S(t), D(t) [m]
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=tolerance)
        for ours, theirs in zip(fast[2:4], flown[2:4]):                 # dD/dt, v_h [m/s]
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=10 * tolerance)
    assert arcs == {0} if bounces == 0 else bounces in arcs     # all before it, or some after


def test_the_first_guess_is_the_aims_drift_by_hand_and_near_the_fixed_point(airless):
    """
    Step 1 starts from T' = T - D(t*): the airless aim's kick q0* for T, its time t*.

    By hand before the first bounce without air (eq. 15): D = (v + omega z x r_b) t* with r_b
    the aim's ball position (translation and rotation). For the paper's targets from a robot
    driving at 2 m/s and turning at 2 rad/s that T' lies nearer to the T' of step 1's answer
    (where the standing path of its kick is at its time) than T does: a median under 0.2 of
    T's distance (0.9-1.6 m), under 0.6 at worst (the aim's ball starts lower than the map's,
    and its apex comes earlier than the crossing the planner picks).
    """
    moving = moving_planner(airless)
    twist = (2.0, 0.5, 2.0)
    moving.set_odometry((0.0, 0.0, 0.0), twist, 0.0)
    fire_pose = predict_pose(np.zeros(3), np.array(twist), FIRE_DELAY)
    ratios = []
    for target in PAPER_TARGETS:
        local = MovingPlanner._local(target, np.zeros(3), fire_pose)    # T in the fire's frame
        desired = moving.planner.desired_state(local, 0)
        t, (x, y) = float(desired.time_of_arrival), desired.ball_state[0:2].tolist()
        expected = ((twist[0] - twist[2] * y) * t, (twist[1] + twist[2] * x) * t, 0.0)
        assert moving._aim_drift(local, 0, list(twist)) == pytest.approx(expected, abs=1e-12)
        plan = moving.plan(target, 0, 0.0)
        assert plan.status == OK, plan.reason
        guess = np.subtract(local, expected)
        ratios.append(np.linalg.norm(guess - plan.shot.target)
                      / np.linalg.norm(np.subtract(local, plan.shot.target)))
    assert max(ratios) < 0.6 and np.median(ratios) < 0.2
