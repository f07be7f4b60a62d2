"""
kicker_sim's camera: ``kick/ball_observations`` of each true flight, as a robot's vision does.

After a kick, :func:`turtle_kick.model.estimation.observations.observe` makes the whole track
at once (seeded); each observation is published as a geometry_msgs/PointStamped (the ball centre
in ``frame_id``) stamped with its capture time (the kick's stamp plus its time after the kick),
``observation_latency`` after that capture. A new kick drops what is still pending of the last
one (a camera follows one ball); pending observations are checked once per frame period, so
one leaves up to a period after it is due. ``observation_rate`` 0 switches the camera off.
"""
from __future__ import annotations

from collections import deque

import numpy as np
from rclpy.time import Time
from std_msgs.msg import Header
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.parameters import Param

PARAMETERS = (
    Param('observation_rate', 50.0, 'frame rate of kick/ball_observations (0: no camera)', 'Hz',
          0.0, 1000.0),
    Param('observation_noise', 0.015, 'RMS error per coordinate of an observed ball centre',
          'm', 0.0, 1.0),
    Param('observation_ray_ratio', 2.0, 'noise along the viewing ray over the noise across it',
          '1', 0.1, 10.0),
    Param('observation_latency', 0.03, "delay from a frame's capture to its publication", 's',
          0.0, 1.0),
    Param('observation_dropout', 0.0, 'probability that a frame sees no ball', '1', 0.0, 0.99),
    Param('observation_outliers', 0.0, 'probability that a seen ball is a misdetection 1-4 m '
          'away', '1', 0.0, 0.99),
    Param('observation_duration', 1.5, 'how long after the kick the camera follows the ball',
          's', 0.01, 30.0),
    Param('observation_blind_time', 0.0, 'time after the kick before the camera sees the ball',
          's', 0.0, 10.0),
    Param('camera_height', 0.75, 'height of the camera above the robot centre (x = y = 0)', 'm',
          0.0, 3.0),
)
#: Entropy word of the camera's random stream, apart from kicker_sim's other noise streams.
STREAM = 12


class ObservationPublisher:
    """Publishes the track of each shot on ``kick/ball_observations`` of ``node``."""

    def __init__(self, node, p: dict, frame_id: str, seed: int):
        self.node = node
        self.frame_id = frame_id
        self.enabled = p['observation_rate'] > 0
        self.model = ObservationModel(
            rate=p['observation_rate'] or 1.0, noise=p['observation_noise'],
            ray_ratio=p['observation_ray_ratio'], latency=p['observation_latency'],
            dropout=p['observation_dropout'], outlier_fraction=p['observation_outliers'],
            duration=p['observation_duration'], blind_time=p['observation_blind_time'],
            camera=(0.0, 0.0, p['camera_height']))
        self.rng = np.random.default_rng([seed, STREAM])
        self.publisher = topics.publisher(node, topics.BALL_OBSERVATIONS)
        self.pending: deque = deque()
        self.timer = None

    def on_shot(self, flight, kick_stamp_ns: int) -> None:
        """Queue the track of ``flight`` (times after the kick at ``kick_stamp_ns``)."""
        if not self.enabled:
            return
        track = observe(flight, self.model, self.rng)
        self.pending.clear()
        for t, xyz in zip(track.times, track.positions):
            capture = kick_stamp_ns + int(round(t * 1e9))
            self.pending.append((capture + int(round(self.model.latency * 1e9)), capture, xyz))
        if self.timer is None and self.pending:
            # One check per frame period: a frame leaves at most a period after it is due, and
            # the node's other timers (the lever, the sensors) keep the executor.
            self.timer = self.node.create_timer(1.0 / self.model.rate, self._publish_due)

    def _publish_due(self) -> None:
        now = self.node.get_clock().now().nanoseconds
        while self.pending and self.pending[0][0] <= now:
            _, capture, xyz = self.pending.popleft()
            header = Header(stamp=Time(nanoseconds=capture).to_msg(), frame_id=self.frame_id)
            self.publisher.publish(messages.point_stamped(xyz, header))
        if not self.pending:
            self.node.destroy_timer(self.timer)
            self.timer = None
