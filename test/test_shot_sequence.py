"""kick_planner's shot sequence, driven by a fake clock on the shipped map (no ROS)."""
import pytest
from turtle_kick.app.moving_shot import MotionSettings, MovingPlanner
from turtle_kick.app.planner import LEVER_NOT_SETTLED, Planner, PlannerSettings, STALE_SENSORS
from turtle_kick.app.shot_sequence import (
    Abort, AIMING, Command, COOLDOWN, Fire, IDLE, Ready, Rejected, SequenceSettings, ShotSequence)
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.robot.handling import potentiometers_from_offset
from turtle_kick.model.robot.motion import predict_pose

TARGET, OTHER = (4.5, 0.0, 1.008), (5.5, 0.0, 0.551)
START, STEP = 100.0, 0.004         # s: the fake clock's start and the check period (250 Hz)
SETTINGS = SequenceSettings(bounces=0, lever_tolerance=0.05, settle_time=0.05,
                            settle_timeout=1.0, cooldown=2.0)


@pytest.fixture(scope='module')
def shipped():
    return load_checked_map(ball_file='ball_paper.yaml')


class Bench:
    """
    A shot sequence and a robot whose sensors read fresh at every step of a fake clock.

    With ``delivering`` False the readings still come, stamped when they came, but wait, as in
    the queue of an executor that fell behind, until the sequence asks ``refresh()`` for them.
    """

    def __init__(self, shipped, lever_error=0.01, blocked=lambda: None):
        static_map, robot = shipped
        self.planner = Planner(static_map, robot, settings=PlannerSettings(
            settle_time=SETTINGS.settle_time, settle_tolerance=0.002))
        self.sequence = ShotSequence(self.planner, SETTINGS, blocked, self.refresh)
        self.volts = [float(v) for v in potentiometers_from_offset(
            robot.handler, robot.ball.radius, (0.01, 0.0))]
        self.voltage = robot.solenoid.nominal_voltage * 0.95
        self.now, self.lever, self.lever_error, self.handler_alive = START, 0.0, lever_error, True
        self.delivering, self.held, self.refreshes = True, [], 0
        self.feed()

    def feed(self) -> None:
        readings = [(self.planner.set_capacitor_voltage, (self.voltage, self.now)),
                    (self.planner.set_lever_angle, (self.lever, self.now))]
        if self.handler_alive:
            readings.append((self.planner.set_potentiometers, (*self.volts, self.now)))
        if not self.delivering:
            self.held += readings
            return
        for deliver, args in readings:
            deliver(*args)

    def refresh(self) -> bool:
        self.refreshes += 1
        for deliver, args in self.held:
            deliver(*args)
        held, self.held = bool(self.held), []
        return held

    def accept(self, target, refusal=None):
        decision = self.sequence.accept(target, self.now, refusal)
        if isinstance(decision, Command):    # an instant lever, settling off by its error
            self.lever = decision.plan.lever_angle + self.lever_error
        return decision

    def run(self, seconds: float) -> list:
        """Step the clock for ``seconds``; return the decisions of the ticks, with their times."""
        decisions = []
        for _ in range(round(seconds / STEP)):
            self.now += STEP
            self.feed()
            decision = self.sequence.tick(self.now, self.lever)
            if decision is not None:
                decisions.append((self.now, decision))
        return decisions


def test_a_target_is_aimed_settled_fired_once_and_ready_after_the_cooldown(shipped):
    bench = Bench(shipped)
    command = bench.accept(TARGET)
    assert isinstance(command, Command) and not command.replaces
    assert bench.sequence.state == AIMING and command.plan.reachable
    assert bench.run(SETTINGS.settle_time - 2 * STEP) == []     # before settle_time: nothing
    fired = bench.run(0.1)
    assert len(fired) == 1
    fired_at, fire = fired[0]
    assert isinstance(fire, Fire) and bench.sequence.state == COOLDOWN
    assert fired_at - START >= SETTINGS.settle_time and fire.time == fired_at
    assert fire.lever_angle_cmd == command.plan.lever_angle
    assert fire.lever_angle == pytest.approx(command.plan.lever_angle + 0.01)
    # The refined plan: re-solved for the measured lever angle and capacitor voltage.
    assert fire.plan.lever_angle == pytest.approx(fire.lever_angle)
    assert fire.plan.duty_cycle != command.plan.duty_cycle
    assert fire.duty == pytest.approx(fire.plan.duty_cycle) and 0.0 <= fire.duty <= 1.0
    assert bench.sequence.ready_at == fired_at + SETTINGS.cooldown
    rest = bench.run(SETTINGS.cooldown + 0.01)
    assert len(rest) == 1 and isinstance(rest[0][1], Ready)
    assert rest[0][0] == pytest.approx(fired_at + SETTINGS.cooldown, abs=1.01 * STEP)
    assert rest[0][0] >= bench.sequence.ready_at
    assert bench.sequence.state == IDLE and bench.run(0.1) == []


def test_a_target_during_the_cooldown_is_rejected(shipped):
    bench = Bench(shipped)
    bench.accept(TARGET)
    bench.run(0.1)
    bench.now += 0.5
    rejected = bench.accept(OTHER)
    assert isinstance(rejected, Rejected) and rejected.code == 'cooldown'
    assert rejected.reason == 'cooling down for 1.45 s more (capacitor recharging)'
    assert rejected.target == OTHER and bench.sequence.state == COOLDOWN


def test_a_second_target_while_aiming_replaces_the_first(shipped):
    bench = Bench(shipped)
    first = bench.accept(TARGET)
    bench.run(0.02)
    second = bench.accept(OTHER)
    assert isinstance(second, Command) and second.replaces
    assert second.plan.lever_angle != first.plan.lever_angle
    assert bench.sequence.commanded_at == bench.now
    fired = bench.run(0.1)
    assert [type(d) for _, d in fired] == [Fire] and fired[0][1].plan.target == OTHER
    assert fired[0][0] - bench.sequence.commanded_at >= SETTINGS.settle_time


def test_a_refused_target_while_aiming_cancels_the_pending_shot(shipped):
    bench = Bench(shipped)
    bench.accept(TARGET)
    rejected = bench.accept(OTHER, ('stale_target', 'target stamped 3.00 s ago'))
    assert rejected == Rejected(OTHER, 'stale_target', 'target stamped 3.00 s ago; the '
                                'pending shot is cancelled')
    assert bench.sequence.state == IDLE and bench.run(0.2) == []


def test_an_unreachable_target_is_rejected_without_a_command(shipped):
    bench = Bench(shipped)
    rejected = bench.accept((40.0, 0.0, 1.0))
    assert isinstance(rejected, Rejected) and rejected.code == 'out_of_reach'
    assert bench.sequence.state == IDLE


def test_a_sensor_problem_aborts_the_shot_at_once(shipped):
    bench = Bench(shipped)
    bench.accept(TARGET)
    bench.lever += 0.1                 # not arrived: the shot waits
    assert bench.run(0.1) == []
    bench.handler_alive = False        # the potentiometers stop
    aborted = bench.run(0.2)
    assert len(aborted) == 1 and isinstance(aborted[0][1], Abort)
    assert aborted[0][1].code == STALE_SENSORS and aborted[0][1].target == TARGET
    assert 'potentiometer' in aborted[0][1].reason and bench.sequence.state == IDLE


def test_a_lever_that_does_not_settle_in_time_aborts_the_shot(shipped):
    bench = Bench(shipped, lever_error=0.2)          # beyond lever_tolerance
    command = bench.accept(TARGET)
    aborted = bench.run(SETTINGS.settle_timeout + 0.1)
    assert len(aborted) == 1
    at, abort = aborted[0]
    assert at - START > SETTINGS.settle_timeout and at - START <= SETTINGS.settle_timeout + STEP
    assert abort == Abort(TARGET, LEVER_NOT_SETTLED, 'the measured lever angle did not settle '
                          f'at {command.plan.lever_angle:.4f} rad within 1 s')
    assert bench.sequence.state == IDLE


def test_a_blocked_fire_is_aborted_and_a_stop_cancels(shipped):
    bench = Bench(shipped, blocked=lambda: ('duplicate_planner', 'two planners'))
    bench.accept(TARGET)
    aborted = bench.run(0.1)
    assert [d for _, d in aborted] == [Abort(TARGET, 'duplicate_planner', 'two planners')]
    bench.accept(TARGET)
    assert bench.sequence.stop() == Abort(TARGET, 'shutdown', 'the node is stopping; the '
                                          'pending shot is cancelled')
    assert bench.sequence.state == IDLE and bench.sequence.stop() is None


def test_readings_held_up_on_their_way_are_taken_at_each_tick_while_aiming(shipped):
    """
    A shot whose readings are never delivered (the executor fell behind or missed them) fires.

    Each tick while aiming takes them (refresh), and only then: not while idle or cooling down.
    """
    bench = Bench(shipped)
    bench.delivering = False
    bench.run(0.3)
    assert bench.refreshes == 0                    # idle: no ticks that take readings
    command = bench.accept(TARGET)                 # stale: taken before the verdict
    assert isinstance(command, Command) and bench.refreshes == 1
    fired = bench.run(0.3)
    assert [type(d) for _, d in fired] == [Fire] and bench.sequence.state == COOLDOWN
    ticks = round((fired[0][0] - bench.sequence.commanded_at) / STEP)
    assert bench.refreshes == 1 + ticks
    bench.run(0.1)
    assert bench.refreshes == 1 + ticks            # cooling down: none


def test_a_held_reading_counts_as_old_as_it_is(shipped):
    """The age is from when a reading came, not from when it was handed over: 0.3 s old aborts."""
    bench = Bench(shipped)
    bench.accept(TARGET)
    bench.lever += 0.1                 # not arrived: the shot waits
    bench.run(0.02)
    bench.delivering, bench.handler_alive = False, False
    bench.run(0.1)
    bench.handler_alive = True
    bench.feed()                       # one potentiometer reading held, as old as it gets now
    held_at, bench.handler_alive = bench.now, False
    aborted = bench.run(0.3)
    assert len(aborted) == 1 and isinstance(aborted[0][1], Abort)
    at, abort = aborted[0]
    assert abort.code == STALE_SENSORS and 'potentiometer' in abort.reason
    assert at - held_at > 0.2 >= at - held_at - STEP


# -- the moving planner's hook (doc/moving.md) ----------------------------------------------------
def moving_bench(shipped, twist, max_odometry_age=0.1, fire_delay=0.2):
    """Return a bench whose sequence plans and fires through a MovingPlanner (constant twist)."""
    bench = Bench(shipped)
    moving = MovingPlanner(bench.planner, MotionSettings(max_odometry_age=max_odometry_age,
                                                         fire_delay=fire_delay))
    bench.sequence = ShotSequence(bench.planner, SETTINGS, refresh=bench.refresh, moving=moving)
    feed = bench.feed

    def feed_with_odometry():
        feed()
        if bench.odometry_alive:
            moving.set_odometry(predict_pose((1.0, 2.0, 0.5), twist, bench.now - START), twist,
                                bench.now)
    bench.odometry_alive, bench.feed = True, feed_with_odometry
    bench.feed()
    return bench, moving


def test_a_standing_robot_fires_through_the_moving_hook_as_without_it(shipped):
    """A twist of zero: the moving plan is the standing plan (D = 0), fire for fire."""
    standing = Bench(shipped)
    moving, _ = moving_bench(shipped, (0.0, 0.0, 0.0))
    fires = []
    for bench in (standing, moving):
        assert isinstance(bench.accept(TARGET), Command)
        fires.append(next(d for _, d in bench.run(0.5) if isinstance(d, Fire)))
    assert fires[0].duty == fires[1].duty and fires[0].plan.aim_yaw == fires[1].plan.aim_yaw


def test_odometry_that_falls_silent_while_aiming_refuses_the_fire_naming_it(shipped):
    bench, _ = moving_bench(shipped, (2.0, 0.0, 1.0), max_odometry_age=0.02)
    decision = bench.sequence.accept((3.0, 5.0, 1.0), bench.now, frame='odom')
    assert isinstance(decision, Command), decision
    bench.lever = decision.plan.lever_angle
    bench.odometry_alive = False
    decisions = [d for _, d in bench.run(0.5) if d is not None]
    assert isinstance(decisions[0], Abort) and decisions[0].code == STALE_SENSORS
    assert 'odometry reading' in decisions[0].reason and 'old' in decisions[0].reason


def test_the_fire_is_solved_for_the_pose_fire_latency_ahead_with_the_readings_of_now(shipped):
    """
    A turning robot: the heading at the kick is the decision's plus omega * fire_latency.

    Planned for a kick at once (``fire_delay`` 0), so that the fire comes when the lever has
    settled, whatever the latency.
    """
    fires = {}
    for latency in (0.0, 0.01):
        bench, _ = moving_bench(shipped, (0.0, 0.0, 2.0), fire_delay=0.0)
        bench.sequence.settings = SequenceSettings(**{**SETTINGS.__dict__,
                                                      'fire_latency': latency})
        decision = bench.sequence.accept((4.0, 1.0, 1.0), bench.now, frame='odom')
        bench.lever = decision.plan.lever_angle
        fires[latency] = next(d for _, d in bench.run(0.5) if d is not None)
    assert isinstance(fires[0.01], Fire), fires[0.01]
    turned = fires[0.0].plan.aim_yaw - fires[0.01].plan.aim_yaw
    assert turned == pytest.approx(2.0 * 0.01, abs=2e-3)


@pytest.mark.parametrize('latency', [0.0, 0.02])
def test_a_moving_robots_fire_waits_for_the_kick_its_plan_was_made_for(shipped, latency):
    """
    The lever settles after 0.05 s; the plan was made for a kick 0.2 s after the target.

    The fire comes when that kick is due (its time less the latency, to one tick), not when
    the lever settles: the lever angle was chosen for the pose then, and after a bounce the
    duty cycle and heading cannot make up for a pose 0.15 s off.
    """
    bench, moving = moving_bench(shipped, (0.0, 3.0, 0.0))
    bench.sequence.settings = SequenceSettings(**{**SETTINGS.__dict__, 'fire_latency': latency})
    planned_at = bench.now
    decision = bench.accept(TARGET)
    assert isinstance(decision, Command), decision
    fire_time = bench.sequence.moving_plan.fire_time
    assert fire_time == pytest.approx(planned_at + 0.2)
    when, fire = next((t, d) for t, d in bench.run(0.5) if d is not None)
    assert isinstance(fire, Fire), fire
    assert fire_time - latency <= when + 1e-9 < fire_time - latency + STEP + 1e-9


def test_a_goal_shot_is_fired_as_a_standing_robots_and_refused_while_moving(shipped):
    """
    A plan_with shot (the chooser's, at a goal) through the moving hook.

    Fired as the standing planner's refine while the odometry says the robot stands (within
    2 cm/s: odometry at rest is rarely exactly zero), also where it replaces an aimed
    kick/target shot (whose moving plan it must not fire); refused while the robot moves.
    """
    def plan_with(bench):
        return lambda now: bench.planner.plan(TARGET, 0, now)

    for twist, fires in (((0.0, 0.0, 0.0), True), ((0.01, 0.0, 0.005), True),
                         ((1.0, 0.0, 0.0), False)):
        bench, _ = moving_bench(shipped, twist)
        assert isinstance(bench.sequence.accept(OTHER, bench.now), Command)   # a kick/target
        decision = bench.sequence.accept(TARGET, bench.now, plan_with=plan_with(bench))
        if not fires:
            assert isinstance(decision, Rejected) and 'moves' in decision.reason
            continue
        assert isinstance(decision, Command) and decision.replaces, decision
        assert bench.sequence.moving_plan is None
        bench.lever = decision.plan.lever_angle + bench.lever_error
        fire = next(d for _, d in bench.run(0.5) if d is not None)
        assert isinstance(fire, Fire), fire
        standing = bench.planner.refine(decision.plan, bench.now)
        assert fire.duty == pytest.approx(standing.duty_cycle, abs=1e-9)


def test_a_goal_shot_whose_robot_starts_to_move_is_aborted_at_the_fire(shipped):
    """Standing at the request, moving at 1 m/s by the fire: the fire is aborted, naming it."""
    twist = [0.0, 0.0, 0.0]
    bench, moving = moving_bench(shipped, twist)
    decision = bench.sequence.accept(TARGET, bench.now,
                                     plan_with=lambda now: bench.planner.plan(TARGET, 0, now))
    assert isinstance(decision, Command), decision
    bench.lever = decision.plan.lever_angle + bench.lever_error
    twist[0] = 1.0                               # the bench's odometry reads the list
    abort = next(d for _, d in bench.run(0.5) if d is not None)
    assert isinstance(abort, Abort) and 'moves' in abort.reason, abort


def test_a_fire_delay_beyond_the_settle_timeout_waits_for_its_kick(shipped):
    """A settled lever waiting for a planned kick 1.5 s ahead is not 'not settled' at 1 s."""
    bench, _ = moving_bench(shipped, (0.0, 1.0, 0.0), fire_delay=1.5)
    planned_at = bench.now
    decision = bench.accept(TARGET)
    assert isinstance(decision, Command), decision
    when, fire = next((t, d) for t, d in bench.run(2.0) if d is not None)
    assert isinstance(fire, Fire), fire
    assert when == pytest.approx(planned_at + 1.5, abs=STEP + 1e-9)
