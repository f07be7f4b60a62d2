"""numpy <-> message conversions, RViz markers and status messages (no physics here)."""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Path
import numpy as np
from std_msgs.msg import ColorRGBA, Float64, Header
from visualization_msgs.msg import Marker, MarkerArray

LEVELS = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
          'error': DiagnosticStatus.ERROR}
GREEN, RED, BLUE, ORANGE = ((0.1, 0.8, 0.1), (0.9, 0.1, 0.1), (0.2, 0.4, 1.0), (1.0, 0.6, 0.0))


def stamp_after(stamp: TimeMsg, seconds: float) -> TimeMsg:
    """``stamp`` plus ``seconds``."""
    total = stamp.sec * 1_000_000_000 + stamp.nanosec + int(round(seconds * 1e9))
    return TimeMsg(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)


def float64(value: float) -> Float64:
    return Float64(data=float(value))


def point_xyz(point) -> tuple[float, float, float]:
    return (point.x, point.y, point.z)


def point_stamped(xyz, header: Header) -> PointStamped:
    return PointStamped(header=header, point=_points([xyz])[0])


def twist_stamped(state, header: Header) -> TwistStamped:
    """
    Return a TwistStamped: linear = the ball's velocity, angular = its spin.

    ``state`` [9]: x y z vx vy vz wx wy wz.
    """
    message = TwistStamped(header=header)
    linear, angular = message.twist.linear, message.twist.angular
    linear.x, linear.y, linear.z, angular.x, angular.y, angular.z = (float(v) for v in state[3:9])
    return message


def path(times, states, header: Header) -> Path:
    """Ball positions; each pose is stamped ``header.stamp`` + its time after the kick."""
    message = Path(header=header)
    for t, state in zip(times, states):
        pose = PoseStamped()
        pose.header.frame_id = header.frame_id
        pose.header.stamp = stamp_after(header.stamp, float(t))
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
            float(state[0]), float(state[1]), float(state[2]))
        pose.pose.orientation.w = 1.0
        message.poses.append(pose)
    return message


def _marker(header: Header, namespace: str, kind: int, color, scale: float) -> Marker:
    marker = Marker(header=header, ns=namespace, id=0, type=kind, action=Marker.ADD)
    marker.scale.x = marker.scale.y = marker.scale.z = scale
    marker.color = ColorRGBA(r=color[0], g=color[1], b=color[2], a=1.0)
    marker.pose.orientation.w = 1.0
    return marker


def _points(xyz) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in xyz]


def shot_markers(header: Header, target, states=None, bounces=None, ball_radius: float = 0.1155
                 ) -> MarkerArray:
    """
    Target (green if planned, red if rejected), predicted path and bounce points.

    Without ``states`` (a rejected target) the path and bounce markers are deleted.
    """
    planned = states is not None
    target_marker = _marker(header, 'target', Marker.SPHERE, GREEN if planned else RED,
                            2 * ball_radius)
    if all(math.isfinite(v) for v in target):
        target_marker.pose.position = _points([target])[0]
    else:
        target_marker.action = Marker.DELETE
    path_marker = _marker(header, 'path', Marker.LINE_STRIP, BLUE, 0.02)
    bounce_marker = _marker(header, 'bounces', Marker.SPHERE_LIST, ORANGE, 0.08)
    if planned:
        path_marker.points = _points(np.asarray(states)[:, :3])
        bounce_marker.points = _points(np.asarray(bounces).reshape(-1, 3))
    else:
        path_marker.action = bounce_marker.action = Marker.DELETE
    return MarkerArray(markers=[target_marker, path_marker, bounce_marker])


def _text(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        return ', '.join(_text(v) for v in np.ravel(value))
    if isinstance(value, (bool, np.bool_)):
        return 'true' if value else 'false'
    return f'{float(value):.6g}'


def _flat(values: dict, prefix: str = ''):
    for key, value in values.items():
        if isinstance(value, dict):
            yield from _flat(value, f'{prefix}{key}.')
        elif value is not None:
            yield f'{prefix}{key}', _text(value)


def status(name: str, level: str, message: str, values: dict) -> DiagnosticStatus:
    """
    Return a DiagnosticStatus with ``level`` 'ok', 'warn' or 'error' and the values as text.

    Every value is one plain line a person reads as it is, no JSON: a number as ``%.6g``
    (``0.0125``, ``3``), a flag as ``true``/``false``, a vector or a list as its items joined by
    ``, `` (``6.5, 0, 1.51``; ``vx, vz``; empty: ``''``), text as it is. A nested dict becomes one
    key per leaf, the names joined by dots (``correction.shots``,
    ``correction.estimates.vx.bias``). A value None is left out.
    """
    return DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                            values=[KeyValue(key=key, value=value)
                                    for key, value in _flat(values)])


def status_values(message: DiagnosticStatus) -> dict:
    """
    Return the key/values of a status as a dict of strings, dotted keys as nested dicts.

    The inverse of :func:`status` up to the text: ``correction.shots`` comes back as
    ``values['correction']['shots']``; a reader converts what it needs (``float(text)``, or
    ``float`` per ``', '`` item of a vector).
    """
    values: dict = {}
    for item in message.values:
        *groups, key = item.key.split('.')
        leaf = values
        for group in groups:
            leaf = leaf.setdefault(group, {})
        leaf[key] = item.value
    return values


def shorten(text: str, limit: int = 64) -> str:
    """Return ``text`` cut to ``limit`` characters for a status or log line, saying so."""
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'
