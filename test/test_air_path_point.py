"""
The planner's air evaluation of one path, and the plans with air it makes possible.

Truth: :class:`~turtle_kick.model.air.trajectory.AirTrajectory` (through
``air_path_at_range``), itself tested against scipy's solve_ivp to 1e-6 m (test_air.py).
"""
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from turtle_kick.app.planner import OK, Planner
from turtle_kick.files.config import load_section
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.air.flight import flight_positions
from turtle_kick.model.air.forces import acceleration
from turtle_kick.model.air.path_point import (
    _Arc,
    _bounced,
    _kicked,
    _landed,
    air_range_point,
    arc_apex,
    arc_start,
    flight_point,
    path_state,
)
from turtle_kick.model.air.trajectory import AirTrajectory
from turtle_kick.model.ball import Ball
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.map import inversion
from turtle_kick.model.map.air_range import air_path_at_range
from turtle_kick.model.map.inversion import Inverter
from turtle_kick.model.map.path_gradient import path_point
from turtle_kick.model.robot.handling import potentiometers_from_offset

TURF = load_section(Ball, 'ball', 'ball.yaml')
CONCRETE = load_section(Ball, 'ball', 'ball_concrete.yaml')
PAPER_TARGETS = [(d, 0.0, h) for d in (3.5, 4.5, 5.5, 6.5) for h in (0.551, 1.008, 1.510)]
#: Targets after bounces that the airless aim's v_z0* lets the air model reach (doc/air.md).
BOUNCE_TARGETS = [((4.5, -0.3, 0.15), 1), ((5.5, 0.0, 0.15), 1), ((5.0, 0.2, 0.12), 2)]
NOW = 100.0


def _near_an_arc_end(state, t, bounces, ball):
    """Whether the crossing at t lies within 2 ms of the start or end of arc k."""
    path = AirTrajectory(state, ball)
    ends = [float(path.bounce_time(bounces)), float(path.bounce_time(bounces + 1))]
    return any(abs(t - end) < 2e-3 for end in ends if np.isfinite(end))


@settings(max_examples=60, deadline=None)
@given(speed=st.floats(2.0, 12.0), elevation=st.floats(0.05, 1.2), heading=st.floats(-0.3, 0.3),
       spin=st.tuples(*[st.floats(-30.0, 30.0)] * 3), lift=st.floats(0.0, 0.05),
       target=st.tuples(st.floats(2.0, 9.0), st.floats(-1.0, 1.0), st.floats(0.1, 1.6)),
       bounces=st.integers(0, 2), turf=st.booleans())
def test_air_range_point_is_air_path_at_range_to_two_millimetres(
        speed, elevation, heading, spin, lift, target, bounces, turf):
    """
    The planner's scalar air path (RK4, 0.2 s steps) against the reference integration.

    Its error is largest where a flight passes through the drag crisis (11.7 m/s, 1.3 m/s wide,
    fitted to measured flights): C_d changes within a step there. Over 3,200 random kicks the
    worst was 1.4 mm in height (a 68 degree lob at 11.8 m/s), 0.07 mm sideways, 0.1 ms and
    1.6 mm/s; with the crisis at 17 m/s, outside the kicks' speeds, it was under 0.1 mm. Two
    millimetres are a tenth of the planner's 2 cm; 0.15 s steps would give ~0.5 mm at a third
    more steps of every air path.
    """
    ball = TURF if turf else CONCRETE
    q0 = np.array([0.3 * np.cos(heading), 0.3 * np.sin(heading), ball.radius + lift,
                   speed * np.cos(elevation) * np.cos(heading),
                   speed * np.cos(elevation) * np.sin(heading), speed * np.sin(elevation),
                   *spin])
    found = air_path_at_range(q0, np.array(target), bounces, ball)
    error, yaw, t, valid = (float(v) for v in found)
    point = air_range_point(q0, target, bounces, ball)
    if point.valid != bool(valid):
        # Only where the crossing sits at an arc's end may the two integrations disagree.
        crossing = t if valid else point.time
        assert np.isfinite(crossing) and _near_an_arc_end(q0, crossing, bounces, ball)
        return
    if valid:
        assert abs(point.height_error - error) < 2e-3
        assert abs(point.yaw - yaw) * np.hypot(*target[:2]) < 2e-4
        assert abs(point.time - t) < 2e-4
        vertical = AirTrajectory(q0, ball).states_at(np.array([t]))[..., 5].item()
        assert abs(point.vertical_velocity - vertical) < 3e-3


@settings(max_examples=200, deadline=None)
@given(velocity=st.tuples(*[st.floats(-25.0, 25.0)] * 3),
       spin=st.tuples(*[st.floats(-60.0, 60.0)] * 3), elapsed=st.floats(0.0, 3.0))
def test_the_scalar_force_law_is_air_acceleration(velocity, spin, elapsed):
    """One definition: the arc's law on floats is forces.acceleration on numpy to 1e-12."""
    arc = _Arc(0.0, (0.0, 0.0, 1.0), velocity, spin, TURF)
    rate = float(np.linalg.norm(spin))
    axis = tuple(np.asarray(spin) / (rate + 1e-300))
    expected = acceleration(*velocity, axis, rate * np.exp(-elapsed / TURF.spin_decay_time),
                            TURF)
    np.testing.assert_allclose(arc._accel(elapsed, velocity), expected, rtol=1e-12,
                               atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(velocity=st.tuples(*[st.floats(-25.0, 25.0)] * 3),
       spin=st.tuples(*[st.floats(-60.0, 60.0)] * 3), step=st.floats(0.01, 0.2),
       ball_name=st.sampled_from(['turf', 'concrete', 'airless']))
def test_the_scalar_rk4_step_is_the_flight_paths(velocity, spin, step, ball_name):
    """
    One scheme: the arc's classic RK4 step (floats) is flight_positions' (numpy) to 1e-12 m.

    The arc's position quadrature h/6 (v + 2 v_2 + 2 v_3 + v_4) is the Nystroem form
    h v + h^2/6 (a + a_2 + a_3) of flight.py; two steps, so the second also checks the
    velocity after the first. Without air the arc steps in closed form (the scheme is exact
    for gravity alone): the same.
    """
    ball = {'turf': TURF, 'concrete': CONCRETE, 'airless': CONCRETE.airless()}[ball_name]
    start = (0.3, -0.1, 1.0)
    arc = _Arc(0.0, start, velocity, spin, ball)
    arc.step(step)
    first = arc.p
    arc.step(step)
    expected = flight_positions([*start, *velocity, *spin], ball, [step, 2 * step],
                                max_step=step)
    np.testing.assert_allclose([first, arc.p], expected, rtol=0, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(velocity=st.tuples(st.floats(2.0, 25.0), st.floats(-5.0, 5.0), st.floats(0.0, 10.0)),
       spin=st.tuples(*[st.floats(-60.0, 60.0)] * 3), duration=st.floats(0.0, 1.5),
       turf=st.booleans())
def test_the_scalar_flight_point_is_the_flight_paths(velocity, spin, duration, turf):
    """
    flight_point (one state, floats) is flight_positions (numpy) to 1e-12 m.

    Its velocity is the 8th order path's (AirTrajectory, 20 m up: no bounce) to 1e-3 m/s.
    """
    ball = TURF if turf else CONCRETE
    q0 = [0.3, -0.1, 20.0, *velocity, *spin]
    position, velocity = flight_point(q0, duration, ball)
    np.testing.assert_allclose(position, flight_positions(q0, ball, [duration])[0], rtol=0,
                               atol=1e-12)
    expected = AirTrajectory(np.array(q0), ball).states_at(np.array([duration]))[..., 3:6]
    np.testing.assert_allclose(velocity, expected.reshape(3), rtol=0, atol=1e-3)


@pytest.mark.parametrize('turf', [False, True])
def test_the_scalar_path_state_through_bounces_is_the_batch_paths(turf):
    """
    path_state (one state, floats, through the bounces) is the batch path's state at t.

    In air the 8th order path (AirPath) to 0.2 mm and 2 mm/s, the arc the same; without air
    the closed form (Trajectory) to 1e-12. None only where the batch's ball rolls by t.
    """
    in_air = TURF if turf else CONCRETE
    rng = np.random.default_rng(2)
    for ball, tolerance in ((in_air, 2e-4), (in_air.airless(), 1e-12)):
        flying = 0
        for _ in range(40):
            q0 = np.r_[0.1, 0.0, ball.radius, rng.uniform([3, -1, 1], [9, 1, 6]),
                       rng.uniform(-30, 30, 3)]
            t = rng.uniform(0.05, 2.0)
            found = path_state(q0, t, ball)
            path = ball_path(q0[None], ball)
            state = path.state_at(np.array([t]))[0]
            if found is None:
                assert state[2] == pytest.approx(ball.radius) and state[5] == 0.0
                continue
            flying += 1
            position, velocity, arc = found
            assert arc == int(path.arc_index(np.array([t]))[0])
            np.testing.assert_allclose(position, state[0:3], rtol=0, atol=tolerance)
            np.testing.assert_allclose(velocity, state[3:6], rtol=0, atol=10 * tolerance)
        assert flying > 20


def _walked(q0, t, ball):
    """Fly every arc to the floor (eq. 12-14 at each bounce) until t falls on one: its state."""
    arc, bounces = _kicked(q0, ball), 0
    while arc is not None:
        start = (arc.t, arc.p, arc.v, arc.w, ball, arc.law, arc.a)
        if t <= _landed(arc, 0.2).t:
            flown = _Arc(*start)
            flown.run(t - flown.t, 0.2)
            return flown.p, flown.v, bounces
        arc, bounces = _bounced(arc), bounces + 1
    return None


def _landings(q0, ball, count=2):
    """Return the times of the first ``count`` landings of q0 (fewer where it rolls first)."""
    arc, times = _kicked(q0, ball), []
    while arc is not None and len(times) < count:
        times.append(_landed(arc, 0.2).t)
        arc = _bounced(arc)
    return times


@pytest.mark.parametrize('turf', [False, True])
def test_path_state_is_the_flight_to_each_landing_bit_for_bit(turf):
    """
    path_state is the walk that flies every arc to the floor first (its definition).

    Arc by arc: fly to the floor until t falls on an arc, then fly that arc from its start to
    t. The shortcut (the arc flown to t at once where its height is concave and above the
    floor there) must give the same arc and the same floats, for kicks of up to 14 m/s and 80
    rad/s, at random times and within 1e-9 to 1e-4 s of each landing (where the two flights
    may place the landing a little apart).
    """
    in_air = TURF if turf else CONCRETE
    rng = np.random.default_rng(5)
    for ball in (in_air, in_air.airless()):
        arcs = set()
        for _ in range(150):
            q0 = [0.1, 0.0, ball.radius, *rng.uniform([3, -1, 0.5], [14, 1, 6]),
                  *rng.uniform(-80, 80, 3)]
            times = [float(rng.uniform(0.02, 2.5))]
            times += [landing + side * gap for landing in _landings(q0, ball)
                      for gap in (0.0, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4) for side in (-1, 1)]
            for t in times:
                walked = _walked(q0, t, ball)
                assert path_state(q0, t, ball) == walked, (q0, t)
                arcs.add(None if walked is None else walked[2])
        assert {None, 0, 1, 2} <= arcs


def test_air_range_point_refuses_a_ball_below_the_floor():
    with pytest.raises(ValueError, match='below the floor'):
        air_range_point([0.3, 0, 0.5 * TURF.radius, 8, 0, 3, 0, 0, 0], (5, 0, 1), 0, TURF)


@pytest.fixture(scope='module')
def in_air():
    """Load the shipped map with the shipped ball: real air on FIFA turf."""
    return load_checked_map()


def _planner(shipped):
    static_map, robot = shipped
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, (0.01, 0.0))
    planner.set_potentiometers(float(volts[0]), float(volts[1]), NOW)
    return planner


def _true_miss(plan, ball):
    """Miss of the planned ball state at the target's range, by AirTrajectory."""
    error, yaw, _, valid = air_path_at_range(plan.ball_state, np.array(plan.target),
                                             plan.bounces, ball)
    assert valid, 'the planned path does not meet the target on the planned arc'
    return float(np.hypot(error, yaw * np.hypot(*plan.target[:2])))


@pytest.mark.parametrize('target, bounces', [(t, 0) for t in PAPER_TARGETS] + BOUNCE_TARGETS)
def test_plans_with_air_hit_within_a_millimetre_by_the_air_model(in_air, target, bounces):
    planner = _planner(in_air)
    plan = planner.plan(target, bounces, NOW)
    assert plan.status == OK, plan.reason
    assert _true_miss(plan, in_air[1].ball) < 1e-3
    for stamp in np.linspace(NOW - 0.1, NOW, 11):
        planner.set_lever_angle(plan.lever_angle, stamp)
    fired = planner.refine(plan, NOW)                       # the second step, solve_duty
    assert fired.status == OK, fired.reason
    assert _true_miss(fired, in_air[1].ball) < 1e-3


def test_plans_with_air_on_the_paper_targets_need_no_integrated_batches(in_air, monkeypatch):
    """The defect correction alone: never the finite-difference fallback for these targets."""
    def refuse(*args):
        raise AssertionError('the slow fallback ran')

    monkeypatch.setattr(inversion, 'air_point_along', refuse)
    monkeypatch.setattr(inversion, 'air_path_at_range', refuse)
    planner = _planner(in_air)
    for target in PAPER_TARGETS:
        assert planner.plan(target, 0, NOW).status == OK


def test_the_papers_ball_never_evaluates_the_air(monkeypatch):
    def refuse(*args):
        raise AssertionError('air evaluated for a ball without air')

    monkeypatch.setattr(inversion, 'air_range_point', refuse)
    planner = _planner(load_checked_map(ball_file='ball_paper.yaml'))
    for target in PAPER_TARGETS[::3]:
        assert planner.plan(target, 0, NOW).status == OK


#: Targets after one bounce: the airless solution's path misses arc 1 in air for the first two.
AIR_BOUNCE_TARGETS = [(7.64, -0.25, 0.46), (7.56, -0.3, 0.3), (6.69, 0.0, 0.44),
                      (5.29, -0.31, 0.26), (4.52, -0.13, 0.36)]


@pytest.mark.parametrize('target', AIR_BOUNCE_TARGETS)
def test_plans_with_air_after_a_bounce_put_the_real_apex_on_the_target(
        in_air, target, monkeypatch):
    """Newton on the scalar air paths, without the batched integrations, hits within 1 mm."""
    def refuse(*args):
        raise AssertionError('the batched air paths ran')

    monkeypatch.setattr(inversion, 'air_path_at_range', refuse)
    planner = _planner(in_air)
    plan = planner.plan(target, 1, NOW)
    assert plan.status == OK, plan.reason
    monkeypatch.undo()
    assert _true_miss(plan, in_air[1].ball) < 1e-3
    if not plan.on_bound:
        # The apex rule applied to the real apex: the ball arrives level.
        t = plan.time_of_arrival
        assert abs(AirTrajectory(plan.ball_state, in_air[1].ball).states_at(np.array([t]))
                   [..., 5].item()) < 0.05


@settings(max_examples=40, deadline=None)
@given(speed=st.floats(3.0, 10.0), elevation=st.floats(0.3, 1.0),
       spin=st.tuples(*[st.floats(-60.0, 60.0)] * 2), target=st.floats(4.0, 9.0))
def test_air_range_point_without_air_keeps_the_spin_to_the_bounce(speed, elevation, spin,
                                                                  target):
    """Without air no torque: the grip bounce sees the kick's spin, as the closed form's does."""
    ball = CONCRETE.airless()
    q0 = [0.3, 0.0, ball.radius, speed * np.cos(elevation), 0.0, speed * np.sin(elevation),
          *spin, 0.0]
    point = air_range_point(q0, (target, 0.0, 0.1), 1, ball)
    exact = path_point(q0, (target, 0.0, 0.1), 1, ball)
    assert point.valid == exact.valid
    if exact.valid:
        assert abs(point.height_error - exact.height_error) < 1e-6
        assert abs(point.yaw - exact.yaw) < 1e-6
        assert abs(point.time - exact.time) < 1e-6


def test_the_air_grid_start_integrates_the_flights_to_arc_k_once(in_air, monkeypatch):
    """Consistency: the grid start's shared flights pick the input a search of whole paths does."""
    static_map, robot = in_air
    inverter = Inverter(static_map.reduce(0.01, 0.0, 400.0), robot.ball, reserve=(0.08, 0.05))
    box = tuple(side.tolist() for side in inverter._first_step_box)
    calls = []
    monkeypatch.setattr(inversion, 'arc_start', lambda *args: calls.append(1) or arc_start(*args))
    for target, want_z, real_apex in (((7.64, -0.25, 0.46), 3.0, True),
                                      ((5.3, 0.3, 0.26), 2.5, False)):
        found = inverter._air.grid_start(target, 1, box, want_z, real_apex)
        best, best_cost = None, np.inf
        for duty in np.linspace(box[0][0], box[1][0], 13):
            for lever in np.linspace(box[0][1], box[1][1], 9):
                q = inverter.reduced.point(duty, lever)[0]
                point = air_range_point(q, target, 1, robot.ball)
                arc = point.vertical_velocity if real_apex else q[5] - want_z
                cost = point.height_error ** 2 + (0.1 * arc) ** 2
                if point.valid and cost < best_cost:
                    best, best_cost = (duty, lever), cost
        assert found is not None and found == best
    assert len(calls) == 13 * 9                             # once, for both targets


@pytest.mark.parametrize('target', [AIR_BOUNCE_TARGETS[1], (8.0, 0.0, 0.25)],
                         ids=['apex', 'lowest-speed'])
def test_newton_on_air_paths_differences_only_where_it_steps_from(in_air, target, monkeypatch):
    """
    A converged input costs one air path: its slopes (two more) only serve a next step.

    Both Newtons on the air model's paths: on the apex of arc 1 (the apex rule,
    AirLayer.apex) and on the path at the target's range (the lowest-speed rule, the fallback).
    """
    differenced = []

    def recorded(measure, q0, *args):
        differenced.append(tuple(q0))
        return slopes_along(measure, q0, *args)

    slopes_along = inversion._slopes_along
    monkeypatch.setattr(inversion, '_slopes_along', recorded)
    planner = _planner(in_air)
    plan = planner.plan(target, 1, NOW)
    assert plan.status == OK and differenced               # Newton stepped on the air paths
    inverter = next(iter(planner._inverters.values()))
    final = tuple(inverter.reduced.point(plan.duty_cycle, plan.lever_angle)[0].tolist())
    assert final not in differenced


@settings(max_examples=60, deadline=None)
@given(speed=st.floats(3.0, 12.0), elevation=st.floats(-0.2, 1.2), heading=st.floats(-0.3, 0.3),
       spin=st.tuples(*[st.floats(-40.0, 40.0)] * 3), bounces=st.integers(0, 2),
       turf=st.booleans())
def test_the_scalar_apex_of_arc_k_is_the_batch_paths(speed, elevation, heading, spin, bounces,
                                                     turf):
    """
    arc_apex (floats, RK4) is AirTrajectory.apex (8th order, its own event search) of arc k.

    The time to 0.1 ms, the height to 0.2 mm, the range and the position to 1 mm (v_h times
    the time: the apex is flat in height, not in range); an arc that starts falling has its
    apex at its start; None exactly where arc k does not exist (the ball rolls by bounce k).
    """
    ball = TURF if turf else CONCRETE
    q0 = [0.3 * np.cos(heading), 0.3 * np.sin(heading), ball.radius + 0.05,
          speed * np.cos(elevation) * np.cos(heading), speed * np.cos(elevation) *
          np.sin(heading), speed * np.sin(elevation), *spin]
    apex = arc_apex(q0, bounces, ball)
    path = AirTrajectory(np.array(q0), ball)
    if not np.isfinite(float(path.bounce_time(bounces + 1))) and bounces:
        assert apex is None
        return
    assert apex is not None
    t, height = (float(v) for v in path.apex(bounces))
    state = path.state_at(np.array(t))
    assert apex.time == pytest.approx(t, abs=1e-4)
    assert apex.height == pytest.approx(height, abs=2e-4)
    assert apex.distance == pytest.approx(float(np.hypot(*state[0:2])), abs=1e-3)
    np.testing.assert_allclose((apex.x, apex.y), state[0:2], rtol=0, atol=1e-3)
    if bounces == 0 and q0[5] <= 0:
        assert apex.time == 0.0


@pytest.mark.parametrize('target', AIR_BOUNCE_TARGETS)
def test_the_apex_newton_puts_arc_1s_apex_on_the_target_in_two_steps(
        in_air, target, monkeypatch):
    """
    After a bounce the apex rule by Newton on the apex itself: six air paths at most.

    Truth: AirTrajectory's apex of arc 1 (the 8th order path, not the scalar one Newton ran
    on) within 1 mm of the target's height and 6 mm of its range (Newton stops within 5 mm:
    the ball then arrives within ~1 cm/s of level). The Newton of the fallback (five steps of
    three paths from the airless solution) never runs.
    """
    def refuse(*args):
        raise AssertionError('the fallback ran')

    paths = []
    start = inversion.arc_start
    monkeypatch.setattr(inversion, 'arc_start', lambda *args: paths.append(1) or start(*args))
    monkeypatch.setattr(inversion.AirLayer, 'fallback', refuse)
    plan = _planner(in_air).plan(target, 1, NOW)
    assert plan.status == OK, plan.reason
    assert len(paths) <= 6
    path = AirTrajectory(plan.ball_state, in_air[1].ball)
    t, height = (float(v) for v in path.apex(1))
    assert height == pytest.approx(target[2], abs=1e-3)
    apex_range = float(np.hypot(*path.state_at(np.array(t))[0:2]))
    assert apex_range == pytest.approx(float(np.hypot(*target[:2])), abs=6e-3)


def test_the_duty_cycles_point_is_the_points_first_slope(in_air):
    """The second step's air point differences along the duty cycle alone: the same slope."""
    static_map, robot = in_air
    air = Inverter(static_map.reduce(0.01, 0.0, 400.0), robot.ball, reserve=(0.08, 0.05))._air
    for u, target in (((0.47, -0.03), (4.8, -0.3, 0.3)), ((0.7, 0.15), (7.56, -0.3, 0.3))):
        both, duty = air.point(u, target, 1), air.point(u, target, 1, inputs=(0,))
        assert both is not None and duty is not None
        assert duty.gradient[0] == both.gradient[0] and np.isnan(duty.gradient[1])
        assert duty.error == both.error


def test_the_second_step_stops_at_the_closest_approach_where_no_duty_cycle_hits(in_air):
    """
    After a bounce the height at the target's range peaks in the duty cycle (at arc k's apex).

    A lever settled 0.01 rad above the plan's and a lower capacitor: the peak lies 1.25 mm
    below the target, so no duty cycle hits; the second step's Newton halves its steps until
    |e| falls and ends on the peak (a scan of 3,001 duty cycles), where the undamped one
    overshot off arc 1 and found no duty cycle.
    """
    static_map, robot = in_air
    planner = _planner(in_air)
    planner.set_capacitor_voltage(400.0, NOW)
    target = (4.8, -0.3, 0.3)
    plan = planner.plan(target, 1, NOW)
    lever = plan.lever_angle + 0.01
    for stamp in np.linspace(NOW - 0.1, NOW, 11):
        planner.set_lever_angle(lever, stamp)
    planner.set_capacitor_voltage(395.0, NOW)
    fired = planner.refine(plan, NOW)
    assert fired.status == OK, fired.reason
    reduced = static_map.reduce(0.01, 0.0, 395.0)
    peak = max(point.height_error for point in (
        air_range_point(reduced.point(d, lever)[0], target, 1, robot.ball)
        for d in np.linspace(0.47, 0.50, 3001)) if point.valid)
    assert peak < -1e-3                                     # no duty cycle reaches it
    assert fired.predicted_miss == pytest.approx(-peak, abs=5e-5)


def test_the_apex_newton_starts_from_a_nearby_targets_answer_without_the_airless_solve(
        in_air, monkeypatch):
    """
    A start given (the moving planner's last answer): Newton on the apex from there.

    The airless solution it would start from otherwise is not solved for, and the plan is
    the one a cold plan finds, within that Newton's tolerance (1e-3 of duty and lever).
    """
    planner = _planner(in_air)
    planner.set_capacitor_voltage(400.0, NOW)
    target, nearby = AIR_BOUNCE_TARGETS[2], (6.74, 0.02, 0.45)
    last = planner.plan(target, 1, NOW)
    cold = planner.plan(nearby, 1, NOW)

    def refuse(*args, **kwargs):
        raise AssertionError('the airless solution was solved for')

    monkeypatch.setattr(Inverter, '_direct_solve', refuse)
    warm = planner.plan(nearby, 1, NOW, (last.duty_cycle, last.lever_angle))
    assert warm.status == cold.status == OK
    assert warm.duty_cycle == pytest.approx(cold.duty_cycle, abs=1e-3)
    assert warm.lever_angle == pytest.approx(cold.lever_angle, abs=1e-3)
    assert _true_miss(warm, in_air[1].ball) < 1e-3


def test_the_parabola_step_goes_to_the_nearest_root_ahead_or_to_the_extreme():
    """By hand: e(s) = -1 + 2 s - s^2 / 2 has roots 2 -+ sqrt 2; -1 + s - s^2 has none."""
    def through(e0, slope, curve, x):
        return e0, slope, x, e0 + slope * x + curve * x * x

    assert inversion._parabola_step(*through(-1.0, 2.0, -0.5, 1.0)) == pytest.approx(
        2.0 - np.sqrt(2.0), abs=1e-12)
    assert inversion._parabola_step(*through(-1.0, 1.0, -1.0, 1.0)) == pytest.approx(0.5)
    assert inversion._parabola_step(*through(1.0, -2.0, 0.0, 1.0)) == 0.5     # a line: x / 2


@pytest.mark.parametrize('target', [(5.93, 0.0, 0.52), (5.3, -0.16, 0.47)])
def test_an_apex_below_the_levers_reach_gets_the_closest_approach_at_its_bound(in_air, target,
                                                                               monkeypatch):
    """
    After a bounce these apexes need a lever below its lowest angle: the apex Newton stalls.

    The answer is then the closest approach along the duty cycle with the lever at that bound
    (the same miss as a scan of 3,001 duty cycles there, to 0.1 mm), refused with the reason
    naming the bound, and the fallback's Newton and grid restart never run.
    """
    def refuse(*args, **kwargs):
        raise AssertionError('the fallback ran')

    monkeypatch.setattr(inversion.AirLayer, 'fallback', refuse)
    planner = _planner(in_air)
    planner.set_capacitor_voltage(400.0, NOW)
    plan = planner.plan(target, 1, NOW)
    assert plan.status == 'out_of_reach' and 'lever_angle at its limit' in plan.reason
    inverter = next(iter(planner._inverters.values()))
    solution, _ = inverter.solve(target, 1)
    (low_duty, low_lever), (high_duty, _) = inverter._first_step_bounds
    assert solution.lever_angle == low_lever
    closest = min(abs(point.height_error) for point in (
        air_range_point(inverter.reduced.point(d, low_lever)[0], target, 1, in_air[1].ball)
        for d in np.linspace(low_duty, high_duty, 3001)) if point.valid)
    assert solution.miss == pytest.approx(closest, abs=1e-4)
    assert solution.miss > planner.settings.max_predicted_miss


def test_an_apex_beyond_the_duty_cycles_reach_is_hit_with_the_duty_cycle_at_its_bound(
        in_air, monkeypatch):
    """The apex would need more than the highest duty cycle; the target is hit on arc 1."""
    def refuse(*args, **kwargs):
        raise AssertionError('the fallback ran')

    monkeypatch.setattr(inversion.AirLayer, 'fallback', refuse)
    planner = _planner(in_air)
    planner.set_capacitor_voltage(400.0, NOW)
    plan = planner.plan((6.98, 0.01, 0.23), 1, NOW)
    assert plan.status == OK, plan.reason
    assert plan.on_bound == ('duty_cycle',)
    monkeypatch.undo()
    assert _true_miss(plan, in_air[1].ball) < 1e-3
