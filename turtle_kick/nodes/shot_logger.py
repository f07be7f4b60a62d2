"""
kick_planner's shot log: one rosbag2 (MCAP) bag per fired shot (:mod:`turtle_kick.files.shot_log`).

At the fire the node hands over what it knows (:meth:`ShotLogger.fired`: a copy of a few
numbers, nothing computed); the logger then collects ``kick/ball_observations`` and
``kick/impact`` for ``shot_log_window`` seconds. When the window closes (or the next shot
fires), the bag is built and written in a worker process
(:func:`~turtle_kick.app.shot_writer.write_logged_shot`), so neither the executor nor the path
from a target to the lever command waits for the disk or for the ~35 ms of Python a bag takes
(on a thread where no process can be made, with a warning at the start).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from turtle_kick.app.planner import ShotPlan
from turtle_kick.app.worker_process import Worker
from turtle_kick.nodes import messages, topics

if TYPE_CHECKING:
    from turtle_kick.files.shot_log import ShotRecord


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class ShotLogger:
    """Collects each fired shot's observations and writes it as a bag below ``directory``."""

    def __init__(self, node, directory: str, window: float):
        # The bag format (rosbags, ~0.3 s to import) is loaded here, at the start of a planner
        # that logs: one that does not log never pays for it, and no shot waits for the import.
        from turtle_kick.app import shot_writer
        from turtle_kick.files import shot_log
        self.shot_log, self.write = shot_log, shot_writer.write_logged_shot
        self.node, self.directory, self.window = node, directory, window
        self.pending: ShotRecord | None = None
        self.observations: list = []
        self.impact = None
        self.writer = Worker('shot_log')
        if self.writer.fallback:
            node.get_logger().warn(f'shot log: {self.writer.fallback}: bags are written on a '
                                   'thread and slow the planner meanwhile')
        self.written = 0
        topics.subscription(node, topics.BALL_OBSERVATIONS, self.on_observation)
        topics.subscription(node, topics.IMPACT, self.on_impact)
        self.timer = node.create_timer(window, self.close_window, autostart=False)

    def fired(self, plan: ShotPlan, duty: float, lever_angle: float, lever_angle_cmd: float,
              potentiometers, fired_at: int) -> None:
        """Begin the record of a shot just fired, closing the window of the previous one."""
        self.close_window()
        node = self.node
        values = {'phase': 'fired', 'status': plan.status, 'bounces': plan.bounces,
                  'duty_cycle': duty, 'lever_angle': lever_angle,
                  'lever_angle_cmd': lever_angle_cmd, 'aim_yaw': plan.aim_yaw,
                  'time_of_arrival': plan.time_of_arrival, 'predicted_miss': plan.predicted_miss,
                  'map_fingerprint': node.planner.static_map.fingerprint,
                  'compensate': node.p['compensate']}
        status = messages.status(node.get_fully_qualified_name(), 'ok', 'fired', values)
        self.pending = self.shot_log.ShotRecord(
            fired_at=fired_at, target=np.array(plan.target, dtype=float),
            left_volts=float(potentiometers[0][0]), right_volts=float(potentiometers[1][0]),
            lever_angle=float(lever_angle), capacitor_voltage=float(plan.capacitor_voltage),
            ball_offset=np.array(plan.ball_offset, dtype=float),
            lever_angle_cmd=float(lever_angle_cmd), duty_cycle=float(duty),
            aim_yaw=float(plan.aim_yaw),
            planned_state=np.array(plan.ball_state, dtype=float), path_times=np.zeros(0),
            path_positions=np.zeros((0, 3)), observation_stamps=np.zeros(0, dtype=np.int64),
            observation_positions=np.zeros((0, 3)), frame_id=node.p['frame_id'],
            values=messages.status_values(status))
        self.plan, self.observations, self.impact = plan, [], None
        self.timer.reset()

    def on_observation(self, message) -> None:
        # A frame captured before the fire sees the last ball (its camera frames come late).
        captured = _ns(message.header.stamp)
        if self.pending is not None and captured >= self.pending.fired_at:
            self.observations.append((captured, messages.point_xyz(message.point)))

    def on_impact(self, message) -> None:
        if self.pending is not None:
            self.impact = messages.point_xyz(message.point)

    def close_window(self) -> None:
        """Hand the pending shot, if any, to the writer thread."""
        self.timer.cancel()
        record, self.pending = self.pending, None
        if record is None:
            return
        if self.observations:
            stamps, points = zip(*sorted(self.observations))
            record.observation_stamps = np.array(stamps, dtype=np.int64)
            record.observation_positions = np.array(points, dtype=float)
        record.impact = None if self.impact is None else np.array(self.impact, dtype=float)
        observed = len(record.observation_stamps)
        written = self.writer.submit(self.write, self.directory, record, self.plan,
                                     self.node.robot.ball, self.node.get_namespace())
        written.add_done_callback(lambda done: self._written(done, observed))

    def _written(self, done, observed: int) -> None:
        """Log the bag the worker wrote, or why not (on the worker's result thread)."""
        try:
            path = done.result()
        except Exception as error:  # noqa: BLE001 - a full disk must not stop the kicker
            self.node.get_logger().error(f'shot log not written: {error}')
            return
        self.written += 1
        self.node.get_logger().info(f'shot log {path}: {observed} observations')

    def close(self) -> None:
        """Write the pending shot and wait for the writer."""
        self.close_window()
        self.writer.shutdown(wait=True)
