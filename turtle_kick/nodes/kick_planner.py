"""
kick_planner: target + sensor values -> lever angle, then duty-cycle command (doc/ros.md).

A shot is a small state machine (:mod:`turtle_kick.app.shot_sequence`, which decides; this
node only wires topics, parameters and timers to it), driven by the target callback and a check
timer:

``idle`` --target accepted--> ``aiming``: publish ``kicker/lever_angle_cmd`` (first, it is what
takes time), ``kick/aim_yaw``, the planned ball velocity, the predicted path, markers and an OK
status. The timer (``check_rate``) then waits until the measured lever angle is within
``lever_tolerance`` of the command and has stayed within ``settle_tolerance`` for
``settle_time`` (counted from the command), re-solves the duty cycle for the lever angle and
capacitor voltage measured then (:meth:`Planner.refine`), publishes the refined aim yaw and
then ``kicker/duty_cycle_cmd``: the fire, exactly one per shot; then the refined plan. If the
lever does not settle within ``settle_timeout`` or the re-solve fails, the shot is aborted
(ERROR status, no command).
With ``stamp_fire``, ``kicker/fire_time`` (builtin_interfaces/Time: the fire's instant plus
``fire_latency``) goes out just before the duty-cycle command, for a kicker that kicks at that
instant (kicker_sim's ``honour_fire_time``) rather than on the command's arrival.
``fired`` --> ``cooldown`` for ``cooldown`` seconds while the capacitor recharges: targets are
rejected (WARN, status ``cooldown``); at its end a status ``ready`` is published.

A new target while aiming replaces the pending shot; a rejected one cancels it (the caller no
longer wants the old target). Rejections publish a status with the reason and never a command:
non-finite coordinates, a frame other than ``frame_id`` (an empty frame id means ``frame_id``),
targets behind the robot or out of reach, sensors older than ``max_sensor_age`` or never
received, potentiometers that say there is no ball, a lever that never settles, a target stamped
more than ``max_target_age`` ago (a zero stamp means now), another publisher on
``kicker/duty_cycle_cmd`` (a second planner) or on a sensor topic (a second kicker driver, whose
readings would mix with the first one's: :mod:`turtle_kick.nodes.duplicates`), no kicker
subscribed to the lever and duty-cycle commands yet (``no_kicker``). Before every
fire, in both modes, :meth:`Planner.refine` runs the same sensor checks; while aiming they run
on every tick, so a dead sensor aborts the shot at once naming it. Sensor messages are stamped
with their receipt time on the node clock; a non-finite sensor value counts as no reading. Every
status carries the keys ``phase`` (aiming, fired, rejected, aborted, ready, blocked) and
``status`` (the planner's code, ``cooldown`` or ``internal_error``): level WARN when the robot
is not ready (try again), ERROR when the target cannot be shot or the shot failed.

With ``use_odometry`` (doc/moving.md) it subscribes to ``odom`` (nav_msgs/Odometry:
the pose of ``frame_id`` in ``odom_frame_id``, the twist in ``frame_id``), takes targets in
either frame and plans and fires them through
:class:`~turtle_kick.app.moving_shot.MovingPlanner`: odometry older than
``max_odometry_age`` (its header stamp; a zero stamp means its receipt), never received or not
finite rejects a target and refuses the fire, naming it (``stale_sensors``).
"""
from __future__ import annotations

import math
from pathlib import Path
import time
import traceback

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.time import Time
from std_msgs.msg import Header
from turtle_kick.app import planner as shot_planner
from turtle_kick.app.moving_shot import BASE_LINK, MotionSettings, MovingPlanner, ODOM
from turtle_kick.app.planner import Planner, PlannerSettings, predicted_path, ShotPlan
from turtle_kick.app.shot_sequence import (
    Abort, AIMING, Command, Fire, IDLE, Ready, Rejected, SequenceSettings, ShotSequence)
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.map.inversion import ROUTES
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.diagnostics import Diagnostics, planner_parts, SensorMonitor, ShotCounter
from turtle_kick.nodes.duplicates import DuplicateGuard
from turtle_kick.nodes.executors import PARAMETER as EXECUTOR
from turtle_kick.nodes.goal_requests import GoalRequests, PARAMETERS as GOAL_PARAMETERS
from turtle_kick.nodes.listeners import Listeners
from turtle_kick.nodes.parameters import declare, NodeConfigError, Param
from turtle_kick.nodes.runner import run_node
from turtle_kick.nodes.runtime_parameters import check_planner, PLANNER_TUNABLE, RuntimeParameters
from turtle_kick.nodes.shot_learning import PARAMETERS as LEARNING_PARAMETERS, ShotLearning
from turtle_kick.nodes.shot_logger import ShotLogger
from turtle_kick.nodes.storage import Storage

PARAMETERS = (
    Param('map_file', '', 'static map file; empty: static_map.json in the config directory'),
    Param('robot_file', 'robot.yaml', 'robot parameter file (a path, or a name in the config '
          'directory) the map must have been built from'),
    Param('ball_file', 'ball.yaml', 'ball, air and field parameter file of the model the '
          'planner flies'),
    Param('frame_id', 'base_link', 'frame targets must be given in (an empty frame id means '
          'this one); also the frame of the published plan'),
    Param('bounces', 0, 'bounces before the ball reaches the target', '1', 0, 3),
    Param('route', 'direct', f'inversion route, one of {", ".join(ROUTES)}'),
    Param('compensate', True, 'use the measured capacitor voltage and re-solve the duty cycle '
          'for the measured lever angle before firing (false: as the paper did, plan at the '
          "nominal voltage and fire the first step's duty cycle)"),
    Param('max_sensor_age', 0.2, 'oldest sensor value a plan may use', 's', 0.001, 10.0),
    Param('lever_tolerance', 0.05, 'largest difference between the measured and the commanded '
          'lever angle at which the lever counts as arrived', 'rad', 0.0, 1.0),
    Param('settle_tolerance', 0.002, 'largest spread of the measured lever angle over '
          'settle_time for the lever to count as settled', 'rad', 0.0, 0.1),
    Param('settle_time', 0.05, 'time the measured lever angle must stay within '
          'settle_tolerance', 's', 0.005, 2.0),
    Param('settle_timeout', 1.0, 'time after the lever command within which the lever must '
          'settle, else the shot is aborted', 's', 0.01, 30.0),
    Param('cooldown', 2.0, 'time after a fire during which targets are rejected while the '
          'capacitor recharges', 's', 0.0, 60.0),
    Param('check_rate', 250.0, 'rate of the lever-settled check while a shot is pending',
          'Hz', 1.0, 2000.0),
    Param('max_target_age', 1.0, 'oldest target stamp accepted (a zero stamp means now): a '
          'moving robot must not shoot at a target computed from where it was', 's', 0.001,
          60.0),
    Param('use_odometry', False, 'plan and fire from the moving robot with its odometry (odom) '
          'and take targets in odom_frame_id too (false: a standing robot, as the paper)'),
    Param('odom_frame_id', 'odom', 'world-fixed frame of the odometry and of targets given in '
          'the world (with use_odometry)'),
    Param('max_odometry_age', 0.1, 'oldest odometry a plan or a fire may use (with '
          'use_odometry)', 's', 0.001, 10.0),
    Param('fire_delay', 0.2, 'with use_odometry: time from a target to its kick that the '
          'lever angle is planned for (the pose predicted then); a moving robot fires no '
          'earlier (0: as soon as the lever settles, the duty cycle and heading re-solved for '
          'the pose then)', 's', 0.0, 2.0),
    Param('fire_latency', 0.0, 'time from the duty-cycle command to the kick: with '
          'use_odometry the fire is solved for the pose predicted that far ahead', 's', 0.0,
          0.1),
    Param('stamp_fire', False, 'publish kicker/fire_time (the fire plus fire_latency) just '
          'before each duty-cycle command, so that a kicker that honours it kicks at that '
          'instant instead of when the command arrives'),
    Param('shot_log_dir', '', 'directory to write one rosbag2 (MCAP) bag per fired shot into; '
          'empty: no shot log'),
    Param('shot_log_window', 1.5, 'time after a fire during which the ball observations and '
          'the impact go into its shot log', 's', 0.1, 30.0),
) + LEARNING_PARAMETERS + GOAL_PARAMETERS + (EXECUTOR,)
#: Statuses that mean "the robot is not ready, try again"; the rest mean "this cannot be shot".
#: Time [s] from a lever command to its plan's predicted path and markers.
PREDICTION_DELAY = 0.005
NO_KICKER = 'no_kicker'
NOT_READY = {shot_planner.STALE_SENSORS, shot_planner.NO_BALL, shot_planner.CAPACITOR_CHARGING,
             'cooldown', 'stale_opponents', NO_KICKER}
DUPLICATE_PLANNER, STALE_TARGET = 'duplicate_planner', 'stale_target'
DUPLICATE_SENSOR = 'duplicate_sensor'


class KickPlanner(Node):
    """Plans and fires kicks to targets with the static map (turtle_kick.app.planner)."""

    def __init__(self):
        super().__init__('kick_planner')
        self.p = declare(self, PARAMETERS, PLANNER_TUNABLE)
        inconsistent = check_planner(self.p)
        if inconsistent:
            raise NodeConfigError(inconsistent)
        static_map, self.robot = load_checked_map(self.p['map_file'] or None, self.p['robot_file'],
                                                  self.p['ball_file'])
        self.planner = Planner(static_map, self.robot, settings=self._settings())
        self.moving = (MovingPlanner(self.planner, MotionSettings(
            max_odometry_age=self.p['max_odometry_age'], fire_delay=self.p['fire_delay']))
            if self.p['use_odometry'] else None)
        self.sequence = ShotSequence(self.planner, self._sequence_settings(), self._blocked,
                                     self._refresh_sensors, self.moving)
        RuntimeParameters(self, self.p, PLANNER_TUNABLE, check_planner, self._apply_settings)
        self.sensors = SensorMonitor(('left potentiometer', 'right potentiometer',
                                      'lever angle', 'capacitor voltage'))
        self.shots = ShotCounter()
        self.storage = Storage(self.get_logger())
        self.potentiometers = [None, None]    # (volts, stamp) of the left and right one
        self.lever_angle = None               # the latest measured lever angle [rad]
        self.listeners = Listeners(self, (topics.LEVER_ANGLE_CMD, topics.DUTY_CYCLE_CMD))
        self.pub = dict(self.listeners.publishers)
        self.pub.update((topic, topics.publisher(self, topic)) for topic in (
            topics.FIRE_TIME, topics.AIM_YAW, topics.PLANNED_BALL_VELOCITY, topics.PREDICTED_PATH,
            topics.MARKERS, topics.STATUS))
        self._sensor_subscriptions = [(topics.subscription(self, topic, handler), handler)
                                      for topic, handler in (
            (topics.LEFT_POTENTIOMETER, lambda m, stamp=None: self.on_potentiometer(0, m, stamp)),
            (topics.RIGHT_POTENTIOMETER, lambda m, stamp=None: self.on_potentiometer(1, m, stamp)),
            (topics.LEVER_ANGLE, self.on_lever_angle),
            (topics.CAPACITOR_VOLTAGE, self.on_capacitor_voltage))]
        sensors = [subscription for subscription, _ in self._sensor_subscriptions]
        self._subscribe_odometry()
        topics.subscription(self, topics.TARGET, self.on_target)
        self.goals = GoalRequests(self, static_map)   # kick/goal, kick/keeper, kick/obstacles
        self.timer = self.create_timer(1.0 / self.p['check_rate'], self.on_tick, autostart=False)
        # The predicted path and markers of a new plan go out a moment after its lever command,
        # so that their ~2 ms of work (in air) never competes with that command's delivery.
        self._prediction = None
        self._fired = None       # the last fired plan (its sensor state readies goal shots)
        self._prediction_timer = self.create_timer(PREDICTION_DELAY, self._publish_prediction,
                                                   autostart=False)
        self.duplicates = DuplicateGuard(
            self, {self.pub[topics.DUTY_CYCLE_CMD]: 'this kick_planner',
                   **dict.fromkeys(sensors, 'the kicker driver')}, self._on_duplicates)
        self.diagnostics = Diagnostics(self, lambda now: planner_parts(self, now),
                                       lambda: self.learning.correction.summary())
        self.shot_logger = (ShotLogger(self, self.p['shot_log_dir'], self.p['shot_log_window'])
                            if self.p['shot_log_dir'] and self.storage.writable(
                                'shot log', Path(self.p['shot_log_dir'])) else None)
        self.learning = ShotLearning(self, static_map, self.robot, self.planner, self.p)
        self.get_logger().info(
            f'ready: map {static_map.fingerprint}, frame {self.p["frame_id"]}, '
            f'{self.p["bounces"]} bounce(s), cooldown {self.p["cooldown"]:g} s')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _settings(self) -> PlannerSettings:
        return PlannerSettings(**{name: self.p[name] for name in (
            'max_sensor_age', 'settle_tolerance', 'settle_time', 'route', 'compensate')})

    def _sequence_settings(self) -> SequenceSettings:
        return SequenceSettings(**{name: self.p[name] for name in (
            'bounces', 'lever_tolerance', 'settle_time', 'settle_timeout', 'cooldown',
            'fire_latency')})

    def _apply_settings(self, names) -> None:
        self.planner.settings = self._settings()
        self.sequence.settings = self._sequence_settings()

    def destroy_node(self):
        """Finish the learning step in progress and the open shot log, then destroy the node."""
        self.learning.close()
        if self.shot_logger is not None:
            self.shot_logger.close()   # the shot whose window is still open, too
        return super().destroy_node()

    # -- sensors -------------------------------------------------------------------------------
    def _finite(self, message, what: str) -> bool:
        if math.isfinite(message.data):
            return True
        self.get_logger().warn(f'ignoring a non-finite {what}', throttle_duration_sec=1.0)
        return False

    def _stamp(self, name: str, stamp: float | None) -> float:
        """Return when a reading of ``name`` came: ``stamp``, or now; never before the last one."""
        times = self.sensors.times[name]
        return self.now() if stamp is None else max(stamp, times[-1] if times else stamp)

    def on_potentiometer(self, side: int, message, stamp: float | None = None) -> None:
        if not self._finite(message, 'potentiometer voltage'):
            return
        name = ('left potentiometer', 'right potentiometer')[side]
        stamp = self._stamp(name, stamp)
        self.potentiometers[side] = (message.data, stamp)
        self.sensors.seen(name, stamp)
        if None not in self.potentiometers:
            (left, left_stamp), (right, right_stamp) = self.potentiometers
            self.planner.set_potentiometers(left, right, min(left_stamp, right_stamp))

    def on_lever_angle(self, message, stamp: float | None = None) -> None:
        if self._finite(message, 'lever angle'):
            stamp = self._stamp('lever angle', stamp)
            self.lever_angle = message.data
            self.planner.set_lever_angle(message.data, stamp)
            self.sensors.seen('lever angle', stamp)

    def on_capacitor_voltage(self, message, stamp: float | None = None) -> None:
        # Checked in either mode; only with compensate does the planner plan with it.
        if self._finite(message, 'capacitor voltage'):
            stamp = self._stamp('capacitor voltage', stamp)
            self.planner.set_capacitor_voltage(message.data, stamp)
            self.sensors.seen('capacitor voltage', stamp)

    def _subscribe_odometry(self) -> None:
        """With use_odometry: odom, also taken by :meth:`_refresh_sensors` (not a sensor)."""
        if self.moving is not None:
            self._sensor_subscriptions.append(
                (topics.subscription(self, topics.ODOM, self.on_odometry), self.on_odometry))

    def on_odometry(self, message, stamp: float | None = None) -> None:
        """Hand the odometry to the moving planner, stamped with its header (zero: receipt)."""
        header = message.header
        if (header.frame_id != self.p['odom_frame_id']
                or message.child_frame_id not in ('', self.p['frame_id'])):
            self.get_logger().warn(
                f"ignoring odometry of '{messages.shorten(message.child_frame_id)}' in "
                f"'{messages.shorten(header.frame_id)}' (expected '{self.p['frame_id']}' in "
                f"'{self.p['odom_frame_id']}')", throttle_duration_sec=1.0)
            return
        stamped = header.stamp.sec + 1e-9 * header.stamp.nanosec
        pose, twist = messages.odometry_values(message)
        self.moving.set_odometry(pose, twist, stamped or (self.now() if stamp is None
                                                          else stamp))

    def _target_frame(self, header) -> tuple[str, float | None]:
        """Return the moving planner's frame of a target and its stamp (None: now)."""
        stamped = header.stamp.sec + 1e-9 * header.stamp.nanosec
        world = self.moving is not None and header.frame_id == self.p['odom_frame_id']
        return ODOM if world else BASE_LINK, stamped or None

    def _refresh_sensors(self) -> bool:
        """
        Hand over the sensor readings the middleware holds but the executor has not delivered.

        Asked by the shot sequence at each tick while aiming: on a loaded machine the tick can
        come before queued readings, and the EventsExecutor can miss a subscription's readings
        for longer than ``max_sensor_age`` (readings waiting in the middleware, none delivered).
        Each is stamped with the time the middleware received it. Returns True if any was taken.
        """
        taken = False
        for subscription, handler in self._sensor_subscriptions:
            with subscription.handle:
                while (sample := subscription.handle.take_message(subscription.msg_type,
                                                                  subscription.raw)) is not None:
                    message, info = sample
                    waited = max(time.time_ns() - info['received_timestamp'], 0) * 1e-9
                    handler(message, self.now() - waited)
                    taken = True
        return taken

    # -- the shot ------------------------------------------------------------------------------
    def on_target(self, message) -> None:
        target = messages.point_xyz(message.point)
        try:
            now = self.now()
            self._decided(self.sequence.accept(target, now, self._refusal(
                message.header.frame_id, message.header.stamp, now),
                *self._target_frame(message.header)))
        except Exception:  # noqa: BLE001 - a bad message must never stop the kicker
            self._internal_error(target)

    def _refusal(self, frame_id: str, stamp, now: float) -> tuple[str, str] | None:
        """Return what is wrong with a target message besides its point (code, reason), or None."""
        stamped = stamp.sec + 1e-9 * stamp.nanosec
        age = now - stamped if stamped else 0.0     # a zero stamp means now
        frames = ('', self.p['frame_id']) + ((self.p['odom_frame_id'],) if self.moving else ())
        if frame_id not in frames:
            expected = "' or '".join(frames[1:])
            return (shot_planner.INVALID_TARGET, f"target frame '{messages.shorten(frame_id)}' "
                    f"is not '{expected}'")
        if abs(age) > self.p['max_target_age']:
            return STALE_TARGET, (
                f'target stamped {age:.2f} s ago' if age > 0 else
                f'target stamped {-age:.2f} s in the future') + (
                f' (max_target_age {self.p["max_target_age"]:g} s)')
        if self.duplicates.current:     # as of the last check; checked afresh before the fire
            return self._duplicate_code(), self._duplicate_reason()
        return self._no_kicker(self.listeners.deaf(topics.LEVER_ANGLE_CMD,
                                                   topics.DUTY_CYCLE_CMD))

    @staticmethod
    def _no_kicker(deaf: list[str]) -> tuple[str, str] | None:
        """
        Return (no_kicker, reason) for the command topics ``deaf`` no kicker listens on, or None.

        The commands are reliable but volatile (:mod:`turtle_kick.nodes.listeners`): a fire
        sent before the kicker's subscription has matched would be lost without a word.
        """
        if not deaf:
            return None
        return NO_KICKER, (f'no kicker subscribed to {" and ".join(deaf)} yet (the kicker driver '
                           'is not running or not yet discovered); refusing to shoot')

    def _blocked(self) -> tuple[str, str] | None:
        """Return why the fire is forbidden now (code, reason): a second publisher, no kicker."""
        if self.duplicates.check():
            return self._duplicate_code(), self._duplicate_reason()
        return (self._no_kicker(self.listeners.deaf(topics.DUTY_CYCLE_CMD, fresh=True))
                or self.goals.blocked(self.sequence.pending.target))

    def on_tick(self) -> None:
        pending = self.sequence.pending
        try:
            self._decided(self.sequence.tick(self.now(), self.lever_angle))
        except Exception:  # noqa: BLE001
            self._internal_error(pending.target if pending else (math.nan,) * 3)

    def _follow(self) -> None:
        """Stop the check timer and the prediction that the sequence's state no longer needs."""
        if self.sequence.state != AIMING:
            self._prediction = None              # an aimed plan's prediction is old news now
        if self.sequence.state == IDLE:
            self.timer.cancel()

    def _decided(self, decision) -> None:
        """Publish and log what the shot sequence decided."""
        self._follow()
        if isinstance(decision, Command):
            self._aim(decision)
        elif isinstance(decision, Fire):
            self._fire(decision)
        elif isinstance(decision, Abort):
            self._publish_status('error', f'aborted: {decision.reason}', 'aborted',
                                 decision.code, decision.target)
            self.get_logger().error(f'shot at {decision.target} aborted: {decision.reason}')
        elif isinstance(decision, Rejected):
            self._reject(decision)
        elif isinstance(decision, Ready):
            self._publish_status('ok', 'ready: the capacitor is recharged', 'ready', 'ok')

    def _aim(self, command: Command) -> None:
        plan = command.plan
        self.pub[topics.LEVER_ANGLE_CMD].publish(messages.float64(plan.lever_angle))
        self.pub[topics.AIM_YAW].publish(messages.float64(plan.aim_yaw))
        self._publish_status('ok', f'aiming: lever to {plan.lever_angle:.4f} rad'
                             + (' (replaces the pending shot)' if command.replaces else ''),
                             'aiming', plan.status, plan.target, plan)
        self._prediction = plan
        self._prediction_timer.reset()
        self.timer.reset()

    def _fire(self, fire: Fire) -> None:
        refined, duty = fire.plan, fire.duty
        self.pub[topics.AIM_YAW].publish(messages.float64(refined.aim_yaw))
        if self.p['stamp_fire']:    # the instant the fire was solved for
            self.pub[topics.FIRE_TIME].publish(Time(
                nanoseconds=round((fire.time + self.p['fire_latency']) * 1e9)).to_msg())
        self.pub[topics.DUTY_CYCLE_CMD].publish(messages.float64(duty))
        if self.shot_logger is not None:   # after the fire: never delays it
            self.shot_logger.fired(refined, duty, fire.lever_angle, fire.lever_angle_cmd,
                                   self.potentiometers, self.get_clock().now().nanoseconds)
        self._publish_plan(refined, 'fired', f'fired: duty cycle {duty:.4f} at lever '
                           f'{fire.lever_angle:.4f} rad')
        self.get_logger().info(f'fired at {refined.target}: duty {refined.duty_cycle:.4f}, '
                               f'predicted miss {1000 * refined.predicted_miss:.1f} mm')
        self.learning.fired(refined, fire.time)
        self._fired = refined

    def publish_learning(self, level: str, message: str, code: str) -> None:
        """
        Publish what a shot's observations did to the learned correction.

        A learned one while no shot aims also readies the goal shots' grid for it.
        """
        self._publish_status(level, message, 'learned', code)
        fired = self._fired
        if (code == 'learned' and self.sequence.pending is None and fired is not None
                and fired.ball_offset is not None):
            # Idle: the next goal decision finds its grid flown with the new correction, for
            # the sensor state of the last fire (the capacitor is still recharging now).
            try:
                self.goals.shots.prepare(fired.ball_offset, fired.capacitor_voltage)
            except Exception:  # noqa: BLE001 - the next goal request flies it instead
                self.get_logger().error(f'goal shots: no grid flown:\n{traceback.format_exc()}')

    def _reject(self, rejected: Rejected) -> None:
        level = 'warn' if rejected.code in NOT_READY else 'error'
        self._publish_status(level, rejected.reason, 'rejected', rejected.code, rejected.target)
        self.pub[topics.MARKERS].publish(messages.shot_markers(self._header(), rejected.target))
        self.get_logger().warn(f'target {rejected.target} rejected: {rejected.reason}',
                               throttle_duration_sec=0.5)

    def _duplicate_code(self) -> str:
        return (DUPLICATE_PLANNER if self.pub[topics.DUTY_CYCLE_CMD].topic_name
                in self.duplicates.current else DUPLICATE_SENSOR)

    def _duplicate_reason(self) -> str:
        return f'{self.duplicates.reason()}; refusing to fire'

    def _on_duplicates(self, found) -> None:
        if found:
            self._publish_status('error', self._duplicate_reason(), 'blocked',
                                 self._duplicate_code())
        elif self.sequence.state == IDLE:
            self._publish_status('ok', 'ready: one publisher on each sensor and command topic '
                                 'again', 'ready', 'ok')

    def on_stop(self) -> None:
        """Say that a pending shot is cancelled when the node is stopped (runner)."""
        aborted = self.sequence.stop()
        if aborted is None:
            return
        self._follow()
        self._publish_status('error', f'aborted: {aborted.reason}', 'aborted', aborted.code,
                             aborted.target)
        self.get_logger().warn(f'shot at {aborted.target} aborted: {aborted.reason}')
        self.pub[topics.STATUS].wait_for_all_acked(Duration(seconds=1.0))

    def _internal_error(self, target) -> None:
        self.sequence.cancel()
        self._follow()
        self.get_logger().error(f'internal error, shot cancelled:\n{traceback.format_exc()}')
        self._publish_status('error', 'internal error, shot cancelled (see the log)',
                             'aborted', 'internal_error', target)

    # -- publishing ----------------------------------------------------------------------------
    def _header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.p['frame_id'])

    def _publish_prediction(self) -> None:
        """Publish the predicted velocity, path and markers of the newest aimed plan (once)."""
        self._prediction_timer.cancel()
        plan, self._prediction = self._prediction, None
        if plan is not None:
            self._publish_predicted(plan)

    def _publish_plan(self, plan: ShotPlan, phase: str, message: str) -> None:
        """Publish what the plan predicts: ball velocity, path, markers, and the status."""
        self._publish_predicted(plan)
        self._publish_status('ok', message, phase, plan.status, plan.target, plan)

    def _publish_predicted(self, plan: ShotPlan) -> None:
        header = self._header()
        self.pub[topics.PLANNED_BALL_VELOCITY].publish(
            messages.twist_stamped(plan.ball_state, header))
        times, states, bounces = predicted_path(plan, self.robot.ball)
        self.pub[topics.PREDICTED_PATH].publish(messages.path(times, states, header))
        self.pub[topics.MARKERS].publish(messages.shot_markers(
            header, plan.target, states, bounces, self.robot.ball.radius))

    def _publish_status(self, level, message, phase, code, target=None, plan=None) -> None:
        values = {'phase': phase, 'status': code, 'target': target}
        if hasattr(self, 'goals'):
            values.update(self.goals.values(target))
        self.shots.count(phase, code)
        if hasattr(self, 'learning'):
            values['correction'] = self.learning.summary()
        if self.storage.lost:
            values['not_saved'] = ', '.join(self.storage.lost)
        if plan is not None:
            values.update(bounces=plan.bounces, lever_angle=plan.lever_angle,
                          duty_cycle=plan.duty_cycle, aim_yaw=plan.aim_yaw,
                          ball_state=plan.ball_state, time_of_arrival=plan.time_of_arrival,
                          predicted_miss=plan.predicted_miss, on_bound=', '.join(plan.on_bound),
                          ball_offset=plan.ball_offset, capacitor_voltage=plan.capacitor_voltage)
            if hasattr(self, 'learning'):
                values.update(self.learning.expected_miss(plan))
        self.pub[topics.STATUS].publish(messages.status(self.get_fully_qualified_name(), level,
                                                        message, values))


def main(args=None) -> int:
    return run_node(KickPlanner, 'kick_planner', PARAMETERS, args, PLANNER_TUNABLE)


if __name__ == '__main__':
    raise SystemExit(main())
