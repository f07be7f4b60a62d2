"""
kick_planner's learning while it plays: observations after each fire -> the online correction.

After each fired shot the node hands :meth:`ShotLearning.fired` what it fired; the ball
observations (``kick/ball_observations``, stamped with their capture time) from the fire until
``learn_window`` later (or the next fire, if sooner) go to the learner
(:class:`turtle_kick.app.learning.ShotLearner`), whose update the planner uses from the next shot
on, in both steps. The
outcome is published on ``kick/status`` (phase ``learned``, status ``learned`` or
``not_learned`` with the reason; a refusal counts the shot's observations left out by reason:
another frame, non-finite, outside the window, after the first bounce, outliers) and every
status carries the correction's state
(:meth:`ShotLearning.summary`). None of this is on the path target -> lever command: it runs
after the fire, from a timer.

The correction is loaded at start from ``correction_file`` (empty: one file per map under
``$ROS_HOME/turtle_kick``, :func:`default_correction_path`) and saved there after each learned
shot and on shutdown. A file that cannot be used (another map, another version, edited, failing a
guard of learning) is not loaded: the log says why with a WARN, and the file is renamed aside
(``<name>.unused-<UTC time>.json``), never overwritten. A directory that cannot be written is
found at start (:mod:`turtle_kick.nodes.storage`): the node learns on, but saves nothing.
"""
from __future__ import annotations

from collections import Counter, deque
import hashlib
import math
import os
from pathlib import Path
import threading
import time
import traceback

from turtle_kick.app.learning import FiredShot, LearnSettings, ShotLearner
from turtle_kick.app.learning_worker import MeasureWorker
from turtle_kick.model.map.online_correction import (
    CorrectionError,
    CorrectionSettings,
    OnlineCorrection,
    Update,
)
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.parameters import Param
from turtle_kick.nodes.timers import OneShotTimer

PARAMETERS = (
    Param('learn', True, 'learn a correction of the map from the observed flight of each fired '
          'shot (kick/ball_observations) and use it in both planning steps'),
    Param('learn_drift', 0.005, 'how fast the world may drift from the map: standard '
          "deviation of the learned velocity correction's change per shot (the filter's "
          'process noise; old shots fade as it accumulates)', 'm/s', 0.0, 0.5),
    Param('learn_significance', 0.99, 'a learned component is applied once it differs from '
          'zero beyond this quantile of its own uncertainty (chi^2, 3 degrees of freedom)', '1',
          0.5, 0.999999),
    Param('learn_through_bounce', False, 'learn from the track across its first bounce too: in '
          'air ~0.6 times the velocity error of the first arc alone, but it leans on the bounce '
          'model (restitution, friction: calibrate --fit ball first)'),
    Param('learn_window', 1.2, 'observations up to this long after a fire belong to its shot',
          's', 0.2, 10.0),
    Param('observation_noise', 0.015, 'RMS error per coordinate of the ball observations '
          'that learning fits (the flight estimate weights them by it)', 'm', 0.001, 1.0),
    Param('observation_ray_ratio', 2.0, 'noise of those observations along the viewing ray '
          'over the noise across it (1: isotropic)', '1', 0.1, 10.0),
    Param('camera_height', 0.75, 'height of the camera above the robot centre (x = y = 0), '
          'where the viewing rays start', 'm', 0.0, 3.0),
    Param('correction_file', '', 'learned correction, loaded at start and saved after each '
          'learned shot and on shutdown; empty: $ROS_HOME/turtle_kick/ (default ~/.ros), one '
          'file per map fingerprint'),
)


def default_correction_path(fingerprint: str) -> Path:
    """
    Return where a map's learned correction lives unless ``correction_file`` names a place.

    Under ``$ROS_HOME/turtle_kick`` (ROS's per-user state, ``~/.ros`` by default), not next to
    the map: an installed package's share directory is not the place for state written at run
    time. The name carries the map's fingerprint, so another map never starts from it.
    """
    home = Path(os.environ.get('ROS_HOME') or Path.home() / '.ros')
    digest = hashlib.sha256(fingerprint.encode()).hexdigest()[:12]
    return home / 'turtle_kick' / f'correction_{digest}.json'


#: Time after the window before the track is used: late observations are still arriving.
LATENCY = 0.1
#: Period [s] at which finished flight estimates are looked for while any is in flight.
COLLECT_PERIOD = 0.05
#: Observations (and dropped ones) kept for the shots to come: 20 s of a 1 kHz camera, a
#: window's worth of a flood (the learner then thins it to LearnSettings.max_points).
BUFFER = 20000


class ShotLearning:
    """The node side of learning: collects observations, runs the learner, keeps the file."""

    def __init__(self, node, static_map, robot, planner, params: dict):
        self.node, self.planner, self.p = node, planner, params
        self.path = (Path(params['correction_file']) if params['correction_file']
                     else default_correction_path(static_map.fingerprint))
        settings = CorrectionSettings(drift=params['learn_drift'],
                                      significance=params['learn_significance'])
        self.saving = params['learn'] and node.storage.writable('learned correction',
                                                                self.path.parent)
        self.correction = self._load(static_map, settings)
        self.learner = ShotLearner(static_map, robot.ball, self.correction, LearnSettings(
            window=params['learn_window'], noise=params['observation_noise'],
            ray_ratio=params['observation_ray_ratio'],
            camera=(0.0, 0.0, params['camera_height']),
            first_arc=not params['learn_through_bounce']))
        self.observations: deque = deque(maxlen=BUFFER)
        self.dropped: deque = deque(maxlen=BUFFER)     # (stamp, reason) of each one left out
        self.pending: FiredShot | None = None
        self.timer = None
        # The flight estimate (~0.1-1 s in air) runs in a worker process, so that it never
        # holds up the executor (a lever settling, the next target) nor, as a thread would,
        # the interpreter's lock; its result is applied to the correction in the executor, by
        # a timer that runs while estimates are in flight (the EventsExecutor has no guard
        # conditions).
        self.worker = None
        self.done: deque = deque()
        self.lock = threading.Lock()
        self.in_flight = 0
        self.collect = node.create_timer(COLLECT_PERIOD, self._apply, autostart=False)
        self.closing = False
        if params['learn']:
            self.worker = MeasureWorker(self.learner)
            if self.worker.fallback:
                node.get_logger().warn(f'learning: {self.worker.fallback}')
            self.planner.set_correction(self.correction.coefficients())
            topics.subscription(node, topics.BALL_OBSERVATIONS, self.on_observation)

    def _load(self, static_map, settings) -> OnlineCorrection:
        fresh = OnlineCorrection.for_map(static_map, settings)
        if not (self.p['learn'] and self.path.is_file()):
            return fresh
        try:
            loaded = OnlineCorrection.load(self.path, static_map.fingerprint, static_map.lower,
                                           static_map.upper)
        except CorrectionError as error:
            kept = self._set_aside()
            self.node.get_logger().warn(f'starting a new correction: {error}; {kept}')
            fresh.reason = f'new: {error}; {kept}'
            return fresh
        self.node.get_logger().info(f'correction loaded from {self.path}: {loaded.reason}')
        return loaded

    def _set_aside(self) -> str:
        """Rename a correction file that cannot be used out of the way; say where it went."""
        stamp = time.strftime('%Y%m%dT%H%M%S', time.gmtime())
        aside = self.path.with_name(f'{self.path.stem}.unused-{stamp}{self.path.suffix}')
        try:
            self.path.rename(aside)
        except OSError as error:
            self.saving = False
            return (f'it cannot be renamed aside ({error}), so it is kept as it is and this '
                    "run's learning is not saved")
        return f'the old file is kept as {aside}'

    def on_observation(self, message) -> None:
        xyz = messages.point_xyz(message.point)
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        frame = message.header.frame_id
        if frame not in ('', self.p['frame_id']):
            self.dropped.append((stamp, f"in frame '{messages.shorten(frame)}' (expected "
                                        f"'{self.p['frame_id']}')"))
        elif not all(math.isfinite(v) for v in xyz):
            self.dropped.append((stamp, 'non-finite'))
        else:
            self.observations.append((stamp, *xyz))

    def fired(self, plan, now: float) -> None:
        """Note a fired shot (the planner's final plan) and learn from it after the window."""
        if not self.p['learn']:
            return
        if self.pending is not None:
            self._learn_safely(until=now)
        self.pending = FiredShot((plan.duty_cycle, plan.lever_angle, *plan.ball_offset,
                                  plan.capacitor_voltage), now, plan.aim_yaw)
        self.timer = OneShotTimer(self.node, self.p['learn_window'] + LATENCY, self._on_timer)

    def _on_timer(self) -> None:
        self._learn_safely(until=math.inf)

    def _learn_safely(self, until: float) -> None:
        try:
            self._learn(until)
        except Exception:  # noqa: BLE001 - learning must never stop the kicker
            self.correction.reset('internal error while learning (see the log)')
            self.planner.set_correction(None)
            self.node.get_logger().error(f'learning failed:\n{traceback.format_exc()}')

    def _learn(self, until: float) -> None:
        if self.timer is not None:
            self.timer.cancel()
            self.timer = None
        shot, self.pending = self.pending, None
        if shot is None:
            return
        track = [o for o in self.observations if shot.time <= o[0] < until]
        times = [o[0] for o in track]
        positions = [o[1:] for o in track]
        end = shot.time + self.p['learn_window']
        dropped = Counter(reason for stamp, reason in self.dropped
                          if shot.time <= stamp < until and stamp <= end)
        future = self.worker.submit(shot, times, positions, dropped)
        self.in_flight += 1          # counted and uncounted in the executor's thread only
        future.add_done_callback(self._measured)
        self.collect.reset()

    def _measured(self, future) -> None:
        """When the worker process answers: queue its measurement for :meth:`_apply`."""
        try:
            measurement, failure = future.result()
        except Exception as error:  # noqa: BLE001 - learning must never stop the kicker
            measurement = Update(False, f'the flight estimate failed ({type(error).__name__} '
                                        'of its process): shot not used')
            failure = ''.join(traceback.format_exception(error))
        if failure:
            self.node.get_logger().error(f'learning failed:\n{failure}')
        with self.lock:
            self.done.append(measurement)

    def _apply(self) -> None:
        """In the executor: apply the finished measurements to the correction and the planner."""
        while True:
            with self.lock:
                if not self.done:
                    if not self.in_flight:
                        self.collect.cancel()
                    return
                measurement = self.done.popleft()
                self.in_flight -= 1
            try:
                self._apply_one(measurement)
            except Exception:  # noqa: BLE001
                self.correction.reset('internal error while learning (see the log)')
                self.planner.set_correction(None)
                self.node.get_logger().error(f'learning failed:\n{traceback.format_exc()}')

    def _apply_one(self, measurement) -> None:
        result = self.learner.update(measurement)
        refused = self.planner.set_correction(self.correction.coefficients())
        if refused:
            result = self.correction.reset(refused)
            self.planner.set_correction(None)
        if result.applied:
            self.save()
        if self.closing:               # shutting down: saved, nobody listens any more
            return
        level = 'ok' if result.applied else 'warn'
        self.node.publish_learning(level, f'{"learned" if result.applied else "not learned"}: '
                                   f'{result.reason}', 'learned' if result.applied
                                   else 'not_learned')
        if result.applied:
            self.node.get_logger().info(f'learning: {result.reason}')
        else:       # rclpy refuses two severities from one call site
            self.node.get_logger().warn(f'learning: {result.reason}')

    def expected_miss(self, plan) -> dict:
        """Return a plan's expected miss [m] with the learned correction as applied and without."""
        if not (self.p['learn'] and plan.reachable and plan.time_of_arrival is not None):
            return {}
        learned, alone = self.correction.expected_miss((plan.duty_cycle, plan.lever_angle),
                                                       plan.time_of_arrival)
        return {'expected_miss_learned': learned, 'expected_miss_map': alone}

    def summary(self) -> dict:
        """Return the correction's state (for every status, as flat keys ``correction.*``)."""
        return self.correction.summary() | {'learn': self.p['learn']}

    def close(self) -> None:
        """Finish the estimate in progress, apply it, and save."""
        self.closing = True
        if self.worker is not None:
            self.worker.shutdown(wait=True)
        self._apply()
        self.save()

    def save(self) -> None:
        if not (self.saving and self.correction.shots):
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.correction.save(self.path)
        except OSError as error:
            self.node.get_logger().error(f'cannot save the correction to {self.path}: {error}')
