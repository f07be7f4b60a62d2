"""
kick_planner's shots at a goal: ``kick/goal``, ``kick/keeper``, ``kick/obstacles`` (doc/ros.md).

A goal request (geometry_msgs/PoseStamped in ``frame_id``: the goal mouth's centre on the floor,
its orientation the direction the goal faces, the yaw about z) runs the shot chooser
(:mod:`turtle_kick.app.goal_shot`, :mod:`turtle_kick.app.shooting`) on the latest keeper
(geometry_msgs/PointStamped) and other robots (geometry_msgs/PoseArray, the positions) and
hands the chosen shot to kick_planner's shot sequence: the same guards (frame, stamp no older
than ``max_target_age``, a second publisher, the cooldown, the sensors), the same aim, refine
and fire as a ``kick/target``. Readings are stamped with their header stamp (a zero stamp: the
time they arrive) and refused older than ``max_opponent_age``, at the choice and again right
before the fire; a reading in another frame is ignored with a warning; a NaN one is kept, and
refuses every goal request until a finite one comes; while a topic has a publisher but no
reading has come, requests are refused too (a keeper not yet seen is not "no keeper").
``stale_opponents`` is a WARN (not ready: try again). The statuses of a goal shot carry
``request: goal``, ``chosen_target``, ``branch``, ``chance``, ``chance_error``, ``best_chance``,
``spread`` (where the kick's spread came from: the configured one, or the residuals of the
last shots the online correction learned from, once there are ``minimum_shots`` of them) and
the best alternative (``alternative.target``, ``.bounces``, ``.branch``,
``.chance``); a rejected request (below ``min_chance``: ``rejected``) carries the best chance
found. ``kick/goal_markers`` shows the goal, the obstacles, the keeper's reach at the chosen
shot's arrival and where the chance's sampled paths cross the goal plane.
"""
from __future__ import annotations

import math

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from turtle_kick.app.goal_shot import goal_target, GoalShots
from turtle_kick.app.shooting import KickSpread, ShootSettings, ShotChooser
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread
from turtle_kick.model.shooting.goal import GoalPose
from turtle_kick.model.shooting.opponents import reach_distance
from turtle_kick.nodes import messages, topics
from turtle_kick.nodes.parameters import Param
from visualization_msgs.msg import Marker, MarkerArray

#: The map's outputs of the launch velocity: a correction of these gives the chooser its spread.
VELOCITY = ('vx', 'vy', 'vz')

PARAMETERS = (
    Param('field_file', 'field.yaml', 'goal parameter file of the shot chooser (a path, or a '
          'name in the config directory)'),
    Param('keeper_file', 'keeper.yaml', 'keeper and field player parameter file of the '
          "shot chooser's opponents"),
    Param('shooting_file', 'shooting.yaml', "the kick's configured spread the shot chooser "
          'assumes'),
    Param('min_chance', ShootSettings.min_chance, 'smallest chance of a goal at which a goal '
          'request is shot (below: rejected with the best chance found)', '1', 0.0, 1.0),
    Param('max_opponent_age', ShootSettings.max_age, 'oldest keeper or obstacle reading a goal '
          'request may use, at the choice and at the fire', 's', 0.001, 10.0),
)
#: Colours of the goal's markers: the frame, the obstacles, the keeper's reach, the crossings.
WHITE, GREY, RED, GREEN = (1.0, 1.0, 1.0), (0.5, 0.5, 0.5), (0.9, 0.1, 0.1), (0.1, 0.8, 0.1)


def goal_pose(pose) -> GoalPose:
    """Return the GoalPose of a geometry_msgs/Pose: its position and its yaw about z."""
    q = pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return GoalPose(pose.position.x, pose.position.y, yaw)


class GoalRequests:
    """The goal, keeper and obstacle subscriptions of a kick_planner ``node``."""

    def __init__(self, node, static_map):
        self.node = node
        p = node.p
        keeper, player = load_opponents(p['keeper_file'])
        self.goal = load_goal(p['field_file'])
        chooser = ShotChooser(static_map, node.robot, self.goal, keeper, player,
                              KickSpread.configured(load_spread(p['shooting_file'])),
                              ShootSettings(min_chance=p['min_chance'],
                                            max_age=p['max_opponent_age']),
                              node.planner.settings)
        self.shots = GoalShots(node.planner, chooser)
        self.markers = topics.publisher(node, topics.GOAL_MARKERS)
        self.readings = {'keeper': topics.subscription(node, topics.KEEPER, self.on_keeper),
                         'obstacles': topics.subscription(node, topics.OBSTACLES,
                                                          self.on_obstacles)}
        topics.subscription(node, topics.GOAL, self.on_goal)

    # -- readings ------------------------------------------------------------------------------
    def _stamp(self, header, what: str) -> float | None:
        """Return a reading's stamp [s] (zero: now), or None if it is in another frame."""
        if header.frame_id not in ('', self.node.p['frame_id']):
            frame = messages.shorten(header.frame_id)
            self.node.get_logger().warn(f"ignoring a {what} reading in frame '{frame}'",
                                        throttle_duration_sec=1.0)
            return None
        stamp = header.stamp.sec + 1e-9 * header.stamp.nanosec
        return stamp if stamp else self.node.now()

    def on_keeper(self, message) -> None:
        stamp = self._stamp(message.header, 'keeper')
        if stamp is not None:
            self.shots.set_keeper((message.point.x, message.point.y), stamp)

    def on_obstacles(self, message) -> None:
        stamp = self._stamp(message.header, 'obstacles')
        if stamp is not None:
            self.shots.set_obstacles([(pose.position.x, pose.position.y)
                                      for pose in message.poses], stamp)

    # -- the request ---------------------------------------------------------------------------
    def on_goal(self, message) -> None:
        node = self.node
        pose = goal_pose(message.pose)
        target = goal_target(pose)
        try:
            now = node.now()
            node._decided(node.sequence.accept(
                target, now, node._refusal(message.header.frame_id, message.header.stamp, now),
                plan_with=lambda now: self.shots.request(pose, now, self._residuals(),
                                                         self._expected())))
            self._publish_markers(pose)
        except Exception:  # noqa: BLE001 - a bad message must never stop the kicker
            node._internal_error(target)

    def _residuals(self):
        """
        Return the learned shots' launch-velocity residuals (n, 3), or None.

        The online correction's (:attr:`OnlineCorrection.misses`), if it corrects the velocity
        (vx, vy, vz); the chooser takes their spread once there are enough of them.
        """
        correction = self.node.learning.correction
        if tuple(correction.settings.components) != VELOCITY:
            return None
        return correction.misses

    def _expected(self) -> tuple[str, ...]:
        """Return the readings someone publishes (a keeper that is there but not yet seen)."""
        return tuple(name for name, subscription in self.readings.items()
                     if self.node.count_publishers(subscription.topic_name))

    def blocked(self, target) -> tuple[str, str] | None:
        """Return why the opponents' readings forbid firing the goal shot at ``target``."""
        if not self.shots.values(target):
            return None                    # not a goal shot
        return self.shots.stale(self.node.now())

    def values(self, target) -> dict:
        """Return the goal shot's status values for a status about ``target``."""
        return self.shots.values(target)

    # -- markers -------------------------------------------------------------------------------
    def _publish_markers(self, pose: GoalPose) -> None:
        header = self.node._header()
        markers = [Marker(header=header, action=Marker.DELETEALL)]

        def marker(namespace, kind, colour, scale, index=0):
            m = Marker(header=header, ns=namespace, id=index, type=kind, action=Marker.ADD)
            m.scale.x = m.scale.y = m.scale.z = scale
            m.color = ColorRGBA(r=colour[0], g=colour[1], b=colour[2], a=0.6)
            m.pose.orientation.w = 1.0
            markers.append(m)
            return m
        if not all(map(math.isfinite, (pose.x, pose.y, pose.yaw))):
            self.markers.publish(MarkerArray(markers=markers))
            return
        half, height = self.goal.inner_width / 2, self.goal.inner_height
        frame = marker('goal', Marker.LINE_STRIP, WHITE, self.goal.post_thickness)
        frame.points = _points(pose.to_base([-half, -half, half, half], [0, height, height, 0]))
        shots, chooser = self.shots, self.shots.chooser
        for index, (x, y) in enumerate(shots.obstacles):
            self._cylinder(marker('obstacles', Marker.CYLINDER, GREY, 1.0, index), x, y,
                           chooser.field_player.body_radius, chooser.field_player.body_height)
        chosen = shots.decision.chosen if shots.decision is not None else None
        if shots.keeper is not None and all(map(math.isfinite, shots.keeper)):
            keeper = chooser.keeper
            grown = float(reach_distance(chosen.time_of_arrival, keeper)) if chosen else 0.0
            self._cylinder(marker('keeper_reach', Marker.CYLINDER, RED, 1.0), *shots.keeper,
                           keeper.body_radius + keeper.frame_extension + grown,
                           keeper.body_height + keeper.frame_extension)
        if chosen is not None and chosen.crossings is not None:
            crossings = marker('crossings', Marker.POINTS, GREEN, 0.03)
            crossings.points = _points(pose.to_base(chosen.crossings[:, 0],
                                                    chosen.crossings[:, 1]))
        self.markers.publish(MarkerArray(markers=markers))

    @staticmethod
    def _cylinder(m: Marker, x: float, y: float, radius: float, height: float) -> None:
        m.pose.position = Point(x=float(x), y=float(y), z=height / 2)
        m.scale.x = m.scale.y = 2 * radius
        m.scale.z = height


def _points(xyz) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in xyz
            if all(map(math.isfinite, p))]
