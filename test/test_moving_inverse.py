"""
The map's inverse for a shot from a moving robot after a bounce (model/map/moving_inverse.py).

Truth: the launched state flown by :func:`~turtle_kick.model.ball.path.ball_path` (in air the
8th-order :class:`~turtle_kick.model.air.trajectory.AirTrajectory` with its own event search,
tested against scipy's solve_ivp in test_air.py; without air the closed form), not the floats
the solver flies (RK4); and, for the planner, the fixed point the solver stands in for
(doc/moving.md) and the full interaction model (kicker_sim's chain, world = model).
"""
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from test_moving_shot import closed_loop, MOTIONS, OFFSET
from turtle_kick.app.planner import OK, OUT_OF_REACH, Planner, rejection
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.aim import APEX, LOWEST_SPEED
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.ball.state import turned
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.map.moving_inverse import _newton_step, moving_pass
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.motion import launch_state_from_origin

#: One-bounce targets in the frame of the fire, and twists (v_x, v_y [m/s], omega [rad/s]).
TARGETS = [(5.0, 0.0, 0.4), (6.0, 0.0, 0.4), (6.5, 0.3, 0.5), (5.5, -0.4, 0.3)]
#: One-bounce targets whose standing rule without air is the lowest-speed launch.
LOW_TARGETS = [(6.0, 0.3, 0.22), (5.5, -0.2, 0.2), (6.5, 0.0, 0.25)]
TWISTS = [(0.0, 3.0, 0.0), (0.0, 0.0, 2.0), (2.12, 2.12, 2.0), (-1.5, 0.5, -1.0)]
NOW = 10.0


@pytest.fixture(scope='module')
def in_air():
    """Load the shipped map with the shipped ball: real air on FIFA turf."""
    return load_checked_map()


@pytest.fixture(scope='module')
def airless():
    """Load the shipped map with the paper's ball (no air, concrete)."""
    return load_checked_map(ball_file='ball_paper.yaml')


def planner_with_sensors(shipped, lever=None) -> Planner:
    static_map, robot = shipped
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, OFFSET)
    planner.set_potentiometers(float(volts[0]), float(volts[1]), NOW)
    if lever is not None:
        for stamp in np.linspace(NOW - 0.1, NOW, 11):
            planner.set_lever_angle(lever, stamp)
    return planner


def launcher(twist):
    def launch(kick):
        return launch_state_from_origin(kick, twist)
    return launch


def flown(shot, twist, ball):
    """Return the batch path of ``shot``'s kick launched from the moving robot."""
    return ball_path(np.array(launch_state_from_origin(shot.ball_state.tolist(), twist)), ball)


def first_step(planner, target, twist, tolerance=2.5e-4):
    """Step 1 with no allowance for the drift: the standing rule's arc for T itself."""
    return planner.plan_from_motion(target, 1, NOW, launcher(twist), (0.0, 0.0), 0.5,
                                    tolerance)


@settings(max_examples=100, deadline=None)
@given(matrix=st.lists(st.floats(-10.0, 10.0), min_size=16, max_size=16),
       r=st.tuples(*[st.floats(-10.0, 10.0)] * 4), n=st.sampled_from([3, 4]))
def test_the_newton_step_is_numpys_solve(matrix, r, n):
    """Gaussian elimination in floats is -J^-1 r by numpy, or None where J is near singular."""
    jacobian = np.array(matrix).reshape(4, 4)[:n, :n]
    columns = [tuple(jacobian[:, j].tolist()) for j in range(n)]
    step = _newton_step(columns, r[:n])
    scale = np.abs(jacobian).max()
    singular = not abs(np.linalg.det(jacobian)) > 1e-12 * scale ** n
    if step is None:
        assert abs(np.linalg.det(jacobian)) <= 1.001e-12 * scale ** n
    elif not singular and np.linalg.cond(jacobian) < 1e6:
        np.testing.assert_allclose(jacobian @ np.array(step), -np.array(r[:n]), rtol=0,
                                   atol=1e-9 * (1 + np.abs(r).max()) * np.linalg.cond(jacobian))


@settings(max_examples=30, deadline=None)
@given(q=st.tuples(*[st.floats(-20.0, 20.0)] * 9), yaw=st.floats(-7.0, 7.0))
def test_turned_is_rotate_in_floats(q, yaw):
    """One state turned in floats is the batch turn (math's and numpy's sine to 1e-12 m)."""
    np.testing.assert_allclose(turned(q, yaw), rotate(np.array(q), yaw), rtol=0, atol=1e-12)


@pytest.mark.parametrize('twist', TWISTS)
@pytest.mark.parametrize('target', TARGETS)
def test_step_1_puts_the_apex_of_arc_1_of_the_launched_path_on_the_target(in_air, target,
                                                                          twist):
    """
    The apex of arc 1 of the ball launched from the moving robot is on the target.

    By the batch integrator (its apex of arc 1: the time to 0.1 ms, the position to 1 mm, as
    test_air_path_point holds the floats to it), not the solver's own floats. Where the apex
    needs a lever beyond the box's, the answer is the pass at the lever's bound: the path is
    then as near the target at the answer's time as it predicts (to 1 mm), and a shot is
    taken only within the planner's largest predicted miss.
    """
    planner = planner_with_sensors(in_air)
    assert planner.desired_state(target, 1).strategy == APEX
    shot = first_step(planner, target, twist)
    assert shot is not None
    path = flown(shot, twist, in_air[1].ball) if shot.reachable else None
    if shot.reachable and not shot.on_bound:
        t, height = (float(v) for v in path.apex(1))
        state = path.state_at(np.array(t))
        assert t == pytest.approx(shot.time_of_arrival, abs=1e-4)
        np.testing.assert_allclose([*state[0:2], height], target, rtol=0, atol=1e-3)
        assert shot.predicted_miss < 2.5e-4
    elif shot.reachable:
        state = path.state_at(np.array(shot.time_of_arrival))
        distance = float(np.linalg.norm(state[0:3] - target))
        assert distance == pytest.approx(shot.predicted_miss, abs=1e-3)
        assert shot.predicted_miss <= planner.settings.max_predicted_miss
    else:
        assert shot.status == OUT_OF_REACH
        assert 'at its limit' in shot.reason


@pytest.mark.parametrize('target', TARGETS[:2] + LOW_TARGETS)
def test_step_1_without_air_keeps_the_standing_rules_arc(airless, target):
    """
    Without air step 1 puts the apex of arc 1 on the target, or the lowest-speed launch.

    By the closed-form path, for each twist: where the standing rule is the apex shot, its
    apex of arc 1 on the target to 1 mm; where it is the lowest-speed launch, the path through
    the target on arc 1 at the answer's time (1 mm), launched with the aim's vertical velocity
    (to 5 mm/s: the Newton's weight T = 0.1 s on it). At least three of the four twists are
    checked so (an answer at an input's bound is the pass with it held, tested below).
    """
    planner = planner_with_sensors(airless)
    desired = planner.desired_state(target, 1)
    checked = 0
    for twist in TWISTS:
        shot = first_step(planner, target, twist)
        assert shot is not None and shot.status in (OK, OUT_OF_REACH), shot and shot.reason
        if not shot.reachable or shot.on_bound:
            continue
        path = flown(shot, twist, airless[1].ball)
        if desired.strategy == APEX:
            t, height = (float(v) for v in path.apex(1))
            state = path.state_at(np.array(t))
            np.testing.assert_allclose([*state[0:2], height], target, rtol=0, atol=1e-3)
        else:
            assert desired.strategy == LOWEST_SPEED
            state = path.state_at(np.array(shot.time_of_arrival))
            np.testing.assert_allclose(state[0:3], target, rtol=0, atol=1e-3)
            assert int(path.arc_index(np.array(shot.time_of_arrival))) == 1
            assert shot.ball_state[5] == pytest.approx(desired.ball_state[5], abs=5e-3)
        checked += 1
    assert checked >= 3


def test_the_held_pass_holds_either_input(airless):
    """
    The pass holds the lever angle (step 2) or the duty cycle (step 1 at the duty's bound).

    From a step-1 shot at 0.01 of duty cycle or -0.01 rad of lever angle off, the held input
    stays as given and the closed-form path passes through the target at the answer's time.
    """
    planner = planner_with_sensors(airless)
    target, twist = (5.5, -0.4, 0.3), (2.12, 2.12, 2.0)
    first = first_step(planner, target, twist)
    assert first.status == OK, first.reason
    inverter = planner._inverter(*planner._sensor_state(target, 1, NOW))
    for free, offset in ((0, (0.0, -0.01)), (1, (0.01, 0.0))):
        u = (first.duty_cycle + offset[0], first.lever_angle + offset[1])
        found = moving_pass(inverter._map_point, inverter._full_bounds, u, first.aim_yaw,
                            first.time_of_arrival, target, 1, launcher(twist),
                            airless[1].ball, 2.5e-4, free=free)
        assert found is not None and found.miss < 2.5e-4
        assert (found.duty_cycle, found.lever_angle)[1 - free] == u[1 - free]
        state = ball_path(np.array(found.launched), airless[1].ball).state_at(
            np.array(found.time))
        np.testing.assert_allclose(state[0:3], target, rtol=0, atol=1e-3)


@pytest.mark.parametrize('target, twist', [((5.5, -0.4, 0.3), (2.12, 2.12, 2.0)),
                                           ((6.0, 0.0, 0.4), (0.0, 3.0, 0.0))])
def test_where_no_pass_hits_the_pass_is_the_nearest(airless, target, twist):
    """
    At a lever 0.02 or 0.04 rad above step 1's no path hits: the pass is the nearest one.

    Against a scan around it by the closed form (31 duty cycles x 31 turns, 0.002 apart, the
    path every ms over 0.2 s on arc 1): none nearer than the pass by 0.05 mm. Newton alone
    stalls at the fold of the paths, 0.4-1.7 mm short of it.
    """
    planner = planner_with_sensors(airless)
    ball = airless[1].ball
    first = first_step(planner, target, twist)
    assert first.status == OK, first.reason
    inverter = planner._inverter(*planner._sensor_state(target, 1, NOW))
    for lift in (0.02, 0.04):
        lever = first.lever_angle + lift
        found = moving_pass(inverter._map_point, inverter._full_bounds,
                            (first.duty_cycle, lever), first.aim_yaw, first.time_of_arrival,
                            target, 1, launcher(twist), ball, 2.5e-4)
        assert found is not None and found.miss > 1e-3            # none hits
        states = [launch_state_from_origin(turned(inverter._map_point((duty, lever))[0], yaw),
                                           twist)
                  for duty in (found.duty_cycle + np.linspace(-0.03, 0.03, 31)).tolist()
                  for yaw in (found.yaw + np.linspace(-0.03, 0.03, 31)).tolist()]
        path = ball_path(np.array(states), ball)
        times = np.broadcast_to(found.time + np.linspace(-0.1, 0.1, 201), (len(states), 201))
        distance = np.linalg.norm(path.states_at(times[0])[..., 0:3] - np.array(target),
                                  axis=-1)
        nearest = np.where(path.arc_index(times.T).T == 1, distance, np.inf).min()
        assert found.miss <= nearest + 5e-5


@pytest.mark.parametrize('target', TARGETS)
def test_at_rest_step_1_is_the_standing_apex_shot(in_air, target):
    """
    Without motion the three-unknown Newton finds the standing planner's apex shot.

    The standing one holds the apex to 0.2 mm in height and 5 mm in range, this one to
    0.25 mm in all three: the same inputs to 0.01 and turn to 0.01 rad.
    """
    planner = planner_with_sensors(in_air)
    standing = planner.plan(target, 1, NOW)
    ours = first_step(planner, target, (0.0, 0.0, 0.0))
    assert standing.status == ours.status == OK, (standing.reason, ours.reason)
    for name in ('duty_cycle', 'lever_angle', 'aim_yaw'):
        assert getattr(ours, name) == pytest.approx(getattr(standing, name), abs=0.01), name


def test_step_2_passes_through_the_target_or_says_how_near(in_air):
    """
    At a held lever the launched path passes through the target, or its miss is measured.

    Step 1 for each target and twist, then the robot's pose at the fire 5 cm and 0.05 rad off
    (the target moves in the frame of the fire) and the lever 0.01 rad off its command: the
    batch integrator's path at the answer's time is within 1 mm of the moved target plus the
    miss the answer predicts (where the lever leaves the target above every arc, the nearest
    pass; 0 where it passes through). At least 10 of the 16 reach step 2 and are fired.
    """
    c, s = np.cos(0.05), np.sin(0.05)
    fired_count = 0
    for target in TARGETS:
        moved = (c * target[0] - s * target[1] + 0.05, s * target[0] + c * target[1],
                 target[2])
        for twist in TWISTS:
            first = first_step(planner_with_sensors(in_air), target, twist)
            if not first.reachable:
                continue
            planner = planner_with_sensors(in_air, first.lever_angle + 0.01)
            fired = planner.refine_from_motion(first, NOW, moved, launcher(twist),
                                               first.time_of_arrival, 5e-4)
            assert fired.status in (OK, OUT_OF_REACH), fired.reason
            if not fired.reachable:
                continue
            fired_count += 1
            assert fired.lever_angle == pytest.approx(first.lever_angle + 0.01, abs=1e-12)
            path = flown(fired, twist, in_air[1].ball)
            state = path.state_at(np.array(fired.time_of_arrival))
            distance = float(np.linalg.norm(state[0:3] - moved))
            assert distance == pytest.approx(fired.predicted_miss, abs=1e-3)
            assert fired.predicted_miss <= planner.settings.max_predicted_miss
    assert fired_count >= 10


@pytest.mark.slow                                       # 10 s: 364 shots, two solvers each
@pytest.mark.parametrize('ball', ['in_air', 'airless'])
@pytest.mark.parametrize('motion', MOTIONS)
def test_one_bounce_shots_on_the_move_within_3_cm_and_as_the_fixed_point(request, ball, motion,
                                                                         monkeypatch):
    """
    World = model: the shots taken land within 3 cm, fired on time and 50 ms late.

    And the Newton takes the same targets as the fixed point alone (the Newton made to
    refuse), each within 3 cm, in air on turf and without air, in both steps; the airless
    targets include the lowest-speed rule's.
    """
    shipped = request.getfixturevalue(ball)
    twist = np.asarray(MOTIONS[motion])
    targets = TARGETS + [(4.0, 0.0, 0.3)] + (LOW_TARGETS if ball == 'airless' else [])
    ours = [closed_loop(shipped, target, 1, twist, late=late)
            for target in targets for late in (0.0, 0.05)]

    def no_apex(self, *args):
        return None                                      # no answer: the fixed point decides

    def no_pass(self, plan, *args):
        return rejection(plan.target, plan.bounces, OUT_OF_REACH, 'made to refuse')
    monkeypatch.setattr(Planner, 'plan_from_motion', no_apex)
    monkeypatch.setattr(Planner, 'refine_from_motion', no_pass)
    theirs = [closed_loop(shipped, target, 1, twist, late=late)
              for target in targets for late in (0.0, 0.05)]
    assert [miss is None for miss, _ in ours] == [miss is None for miss, _ in theirs]
    for miss, fired in ours:
        if miss is None:
            assert fired.status == OUT_OF_REACH, fired.reason
        else:
            assert miss < 0.03
    assert all(miss < 0.03 for miss, _ in theirs if miss is not None)


def test_the_apex_shot_takes_no_standing_plan(in_air, monkeypatch):
    """
    Where the Newton hits, step 1 and step 2 after a bounce in air plan no standing shot.

    The fixed point plans one standing shot per iterate (doc/moving.md, Time).
    """
    standing = []
    for name in ('plan', 'plan_at_lever', 'refine'):
        original = getattr(Planner, name)

        def counted(self, *args, _original=original, **kwargs):
            standing.append(1)
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(Planner, name, counted)
    miss, fired = closed_loop(in_air, (6.0, 0.0, 0.4), 1, np.array([0.0, 3.0, 0.0]), late=0.05)
    assert miss is not None and miss < 0.03, fired.reason
    assert fired.iterations == 1
    assert not standing
