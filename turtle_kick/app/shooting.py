"""
Shoot to score: the shot with the highest chance of a goal past a keeper and defenders.

ROS-free, like :mod:`turtle_kick.app.planner`, whose static map it shares. One call,
:meth:`ShotChooser.choose`, answers a :class:`Decision` for a goal (its pose in base_link), the
keeper's and the other robots' positions (with their stamps) and the sensor state the planner
plans with (ball offset, capacitor voltage):

1. Candidates (:meth:`ShotChooser.candidates`). A grid of input pairs u = (duty cycle, lever
   angle) over the planner's first-step box is flown once per sensor cell (cached). Each target
   of a grid in the mouth (``lateral_targets`` x ``heights``) is then reached, after k = 0..3
   bounces, wherever the height of a grid path at the target's range crosses the target's height
   between two neighbouring lever angles on arc k (linear in the lever angle), the robot turned
   by the yaw that lines the path up with the target. The roots over the duty cycles are the
   inverse's one-parameter family through the target (the planner's rule picks one of them,
   :mod:`turtle_kick.model.map.inversion`), from fast and low (high lever) to slow and high (low
   lever). Two branches of it: ``lob``, where the ball's apex on the arc that crosses the line
   is above the bar (less a ball radius), so it drops into the goal over whatever stands lower
   in front of it, and ``flat``, where it stays below. (The inverse's high-angle branch in the
   strict sense, the steeper of two launch angles at one speed, needs angles above 45 degrees
   in vacuum, beyond the lever's travel.) The lever sets the branch, so the plan keeps it when
   the planner's second step re-solves the duty cycle for the measured lever angle
   (:meth:`Planner.refine <turtle_kick.app.planner.Planner.refine>` keeps the lever angle of
   the plan it refines).
2. A screen: each candidate's path, interpolated between its two grid paths, gets the smallest
   of its margins (mouth, keeper, obstacles) per second of flight; the best of each (bounces,
   branch) and the best overall (``evaluated`` in all) go on.
3. The chance: the kick's spread (:class:`KickSpread`) in the lever angle, the capacitor voltage
   and the launch velocity is carried through the ball model (air, bounces) to the goal plane.
   ``linear`` (default): the spread is moved to the inputs (duty, lever, yaw) that give the same
   launch velocity to first order, the candidate's path and its derivatives in duty and lever
   give each draw's path to first order, and ``samples`` draws of it are tested. The path and
   its derivatives come from the grid's paths (:meth:`ShotChooser._grid_slopes`: quadratic
   through the three nearest, linear between two where a bounce intervenes; the yaw's is a
   rotation), so no path is flown per decision. ``flown``: the same around the candidate's
   own flown path and two more (finite differences), the slower method it replaced (the test
   of the fast one). ``sampled``: each draw's own initial state is flown (brute force; the
   test of the linearisation). A shot scores if the ball centre crosses
   the plane inside the mouth, clear of the posts and bar by a ball radius, clear of every
   obstacle cylinder and of the keeper's reach volume on the way
   (:mod:`turtle_kick.model.shooting`). Common random numbers: every candidate sees the same
   draws, so their ranking is not noise.
4. The choice: the highest chance, ties to the earlier arrival; below ``min_chance``
   ``rejected`` with the best chance found.

The answer carries what the ROS wiring needs: the chosen target (the nominal crossing point),
bounces, branch, chance and its Monte-Carlo standard error, the inputs and the planned initial
ball state; :meth:`Candidate.plan` is the planner's first-step :class:`ShotPlan` of it.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import math

import numpy as np
from turtle_kick.app.planner import OK, PlannerSettings, ShotPlan
from turtle_kick.model.ball.geometry import wrap_angle
from turtle_kick.model.map.inversion import rotate
from turtle_kick.model.map.static_map import StaticMap
from turtle_kick.model.robot import Robot
from turtle_kick.model.shooting import goal as goal_model
from turtle_kick.model.shooting.goal import Goal, GoalPose, OUTCOMES
from turtle_kick.model.shooting.opponents import (
    clearance,
    FieldPlayer,
    Keeper,
    keeper_clearance,
    keeper_touches,
    touches,
)
from turtle_kick.model.shooting.paths import sample_paths, sample_times

SHOOT, REJECTED, INVALID_INPUT, STALE_OPPONENTS, NO_SHOT = (
    'ok', 'rejected', 'invalid_input', 'stale_opponents', 'no_shot')
FLAT, LOB = 'flat', 'lob'
#: What a shot's branch means (the command line's JSON carries it): told by the path, not by
#: the inverse's two launch angles (module docstring, step 1).
BRANCHES = {FLAT: 'the highest point of the ball centre on the arc that crosses the goal line, '
                  'before the line, is below the bar less a ball radius',
            LOB: 'the highest point of the ball centre on the arc that crosses the goal line, '
                 'before the line, is above the bar less a ball radius: it drops in'}
METHODS = ('linear', 'flown', 'sampled')
#: Finite-difference steps of the path's derivatives in (duty cycle, lever angle [rad]) and of
#: the launch velocity in the capacitor voltage [V].
_STEPS = (1e-3, 1e-3)
_VOLTAGE_STEP = 0.5
#: A draw is followed this long [s] after its candidate's nominal arrival (a bounce shot's
#: arrival spreads by a few hundredths of a second); one that has not crossed by then is short.
_LATE = 0.3


@dataclass(frozen=True)
class ShootSettings:
    """The search's sizes, the Monte-Carlo draws and the limits on the inputs' age."""

    min_chance: float = 0.3
    samples: int = 256
    method: str = 'linear'
    # 9 across the 2 m mouth (0.2 m apart): with 5 (0.33 m) the gap between a keeper near its
    # line and a post was often missed (doc/shooting.md, the match demo's seed 0).
    lateral_targets: int = 9
    heights: int = 3
    max_bounces: int = 3
    evaluated: int = 8             # candidates whose chance is computed
    grid: tuple[int, int] = (28, 16)   # duty cycles x lever angles flown per sensor cell
    grid_step: float = 0.02        # s between the grid paths' samples
    step: float = 0.02             # s between the evaluated paths' samples
    horizon: float = 2.5           # s: paths are followed this long at most
    max_age: float = 0.2           # s: oldest keeper or obstacle reading used
    seed: int = 0
    offset_resolution: float = 5e-3    # m: the grid is shared over ball offsets this close
    voltage_resolution: float = 10.0   # V: and over voltages this close

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f'method must be one of {METHODS}')
        if not 0.0 <= self.min_chance <= 1.0:
            raise ValueError('min_chance must be in [0, 1]')
        if self.samples < 2 or self.evaluated < 1:
            raise ValueError('samples must be >= 2 and evaluated >= 1')


@dataclass(frozen=True)
class KickSpread:
    """
    The kick's spread: lever angle sd [rad], capacitor voltage sd [V], launch velocity (3, 3).

    ``velocity_covariance`` [m^2/s^2] is in the kick's frame (x along the shot, z up); ``source``
    says where the numbers come from.
    """

    lever_angle_sd: float
    capacitor_voltage_sd: float
    velocity_covariance: np.ndarray
    source: str
    minimum_shots: int = 10

    @classmethod
    def configured(cls, defaults) -> 'KickSpread':
        """Return the spread of config/shooting.yaml (``SpreadDefaults`` of files.field_config)."""
        return cls(defaults.lever_angle_sd, defaults.capacitor_voltage_sd,
                   np.eye(3) * defaults.launch_velocity_sd ** 2, 'configured (shooting.yaml)',
                   int(defaults.minimum_shots))

    def with_residuals(self, residuals) -> 'KickSpread':
        """
        Return the spread the observed shots' launch velocity residuals (n, 3) show, if enough.

        The residuals are measured minus corrected-map launch velocities (what the online
        correction learns from, :class:`~turtle_kick.model.map.online_correction.OnlineCorrection`
        ``update``), in the kick's frame. With at least ``minimum_shots`` of them their
        covariance replaces the configured one and the input spreads are dropped (the residuals
        contain them); else this spread is returned as it is.
        """
        residuals = np.asarray(residuals, dtype=float).reshape(-1, 3)
        residuals = residuals[np.all(np.isfinite(residuals), axis=1)]
        if residuals.shape[0] < max(self.minimum_shots, 2):
            return self
        return KickSpread(0.0, 0.0, np.cov(residuals, rowvar=False),
                          f'the residuals of {residuals.shape[0]} observed shots',
                          self.minimum_shots)


@dataclass(frozen=True)
class Candidate:
    """One shot: its inputs, its nominal crossing and its chance (None before it is computed)."""

    target: tuple[float, float, float]
    bounces: int
    branch: str
    duty_cycle: float
    lever_angle: float
    aim_yaw: float
    time_of_arrival: float
    score: float
    chance: float | None = None
    chance_error: float | None = None
    outcomes: dict = field(default_factory=dict)
    ball_state: np.ndarray | None = None
    crossings: np.ndarray | None = None       # (N, 2): the draws' (s, z) on the goal plane
    draw_outcomes: np.ndarray | None = None   # (N,): the draws' outcome codes (OUTCOMES)
    grid_cell: tuple[int, int, float] | None = None   # its grid paths (d, l), (d, l + 1), share

    def plan(self, offset, voltage) -> ShotPlan:
        """Return the planner's first-step plan of this shot, for :meth:`Planner.refine`."""
        return ShotPlan(OK, '', self.target, self.bounces, lever_angle=self.lever_angle,
                        duty_cycle=self.duty_cycle, aim_yaw=self.aim_yaw,
                        ball_state=self.ball_state, time_of_arrival=self.time_of_arrival,
                        predicted_miss=0.0, ball_offset=tuple(offset),
                        capacitor_voltage=float(voltage))


@dataclass(frozen=True)
class Decision:
    """
    The answer: its ``status`` and ``reason``, the chosen shot, the ranked others.

    ``status``: ok (shoot ``chosen``), rejected, invalid_input, stale_opponents or no_shot.
    """

    status: str
    reason: str
    chosen: Candidate | None = None
    alternatives: tuple[Candidate, ...] = ()
    best_chance: float = 0.0
    spread_source: str = ''

    @property
    def shoot(self) -> bool:
        return self.status == SHOOT


@dataclass(frozen=True)
class Opponents:
    """The keeper's position (x, y) or None, the other robots' (K, 2), in base_link, stamped."""

    keeper: tuple[float, float] | None = None
    keeper_stamp: float = math.inf
    obstacles: tuple[tuple[float, float], ...] = ()
    obstacles_stamp: float = math.inf


@dataclass
class _Grid:
    """
    The grid's paths: inputs (D, L, 2), sampled points (D, L, M, 3) and per-sample data.

    Per sample (D, L, M): the arc it is on, its range from the robot centre and the highest
    point of its arc so far.
    """

    inputs: np.ndarray
    times: np.ndarray
    points: np.ndarray
    arcs: np.ndarray

    def __post_init__(self):
        self.ranges = np.hypot(self.points[..., 0], self.points[..., 1])
        z, self.highs = self.points[..., 2], np.full(self.arcs.shape, -np.inf)
        for k in range(int(self.arcs.max()) + 1):
            on = self.arcs == k
            self.highs = np.where(on, np.maximum.accumulate(np.where(on, z, -np.inf), -1),
                                  self.highs)


class ShotChooser:
    """Chooses shots with one static map, robot, goal and opponents' models."""

    def __init__(self, static_map: StaticMap, robot: Robot, goal: Goal, keeper: Keeper,
                 field_player: FieldPlayer, spread: KickSpread,
                 settings: ShootSettings = ShootSettings(),
                 planner_settings: PlannerSettings = PlannerSettings()):
        self.static_map, self.robot, self.goal = static_map, robot, goal
        self.keeper, self.field_player, self.spread = keeper, field_player, spread
        self.settings = settings
        ps = planner_settings
        low, high = static_map.lower[:2], static_map.upper[:2]
        self.box = (low + [0.0, ps.lever_reserve], high - [ps.duty_reserve, ps.lever_reserve])
        self.correction_terms = np.zeros((3, 9))
        self._grids: dict = {}

    # -- the sensor state --------------------------------------------------------------------
    def set_correction(self, terms) -> None:
        """
        Follow the planner's learned correction: a new one drops the cached grids.

        ``terms`` (3, 9), as :meth:`Planner.set_correction
        <turtle_kick.app.planner.Planner.set_correction>` takes them; the grids are flown
        with it from then on.
        """
        terms = np.array(terms, dtype=float).reshape(3, 9)
        if not np.array_equal(terms, self.correction_terms):
            self.correction_terms = terms
            self._grids.clear()

    def _reduced(self, offset, voltage):
        reduced = self.static_map.reduce(offset[0], offset[1], voltage)
        return reduced.corrected(self.correction_terms) if np.any(self.correction_terms) \
            else reduced

    def grid(self, offset, voltage) -> _Grid:
        """Return the grid's sampled paths for a sensor state (cached per sensor cell)."""
        s = self.settings
        key = (round(offset[0] / s.offset_resolution), round(offset[1] / s.offset_resolution),
               round(voltage / s.voltage_resolution))
        cached = self._grids.get(key)
        if cached is None:
            if len(self._grids) > 16:
                self._grids.clear()
            snapped = (key[0] * s.offset_resolution, key[1] * s.offset_resolution,
                       key[2] * s.voltage_resolution)
            duty = np.linspace(self.box[0][0], self.box[1][0], s.grid[0])
            lever = np.linspace(self.box[0][1], self.box[1][1], s.grid[1])
            inputs = np.stack(np.meshgrid(duty, lever, indexing='ij'), -1)
            q0 = self._reduced(snapped[:2], snapped[2]).predict(inputs.reshape(-1, 2))
            times = sample_times(s.horizon, s.grid_step)
            states = sample_paths(q0, self.robot.ball, times)
            arcs = _arc_counts(states)
            cached = self._grids[key] = _Grid(inputs, times,
                                              states[..., 0:3].reshape(inputs.shape[:2]
                                                                       + (times.size, 3)),
                                              arcs.reshape(inputs.shape[:2] + (times.size,)))
        return cached

    # -- the decision --------------------------------------------------------------------------
    def choose(self, pose: GoalPose, offset, voltage, opponents: Opponents = Opponents(),
               now: float = 0.0, residuals=None) -> Decision:
        """
        Decide the shot for a goal at ``pose``; ``residuals`` (n, 3) of observed shots, or None.

        Refuses (and changes nothing) a non-finite pose, offset, voltage or opponent, a goal
        behind the robot or facing away from it, and a keeper or obstacle reading older than
        ``max_age`` at ``now`` [s].
        """
        problem = self._input_problem(pose, offset, voltage, opponents, now)
        if problem is not None:
            return Decision(*problem)
        spread = self.spread
        if residuals is not None:
            spread = spread.with_residuals(residuals)
        offset = (float(offset[0]), float(offset[1]))
        candidates = self.candidates(pose, offset, voltage, opponents)
        if not candidates:
            return Decision(NO_SHOT, 'no input in the box puts the ball through the mouth',
                            spread_source=spread.source)
        evaluated = self.evaluate(candidates, pose, offset, voltage, opponents, spread)
        ranked = sorted(evaluated, key=lambda c: (-c.chance, c.time_of_arrival))
        best = ranked[0]
        if best.chance < self.settings.min_chance:
            return Decision(REJECTED, f'the best chance {best.chance:.2f} is below the minimum '
                            f'{self.settings.min_chance:.2f}', None, tuple(ranked), best.chance,
                            spread.source)
        return Decision(SHOOT, '', best, tuple(ranked[1:]), best.chance, spread.source)

    def _input_problem(self, pose, offset, voltage, opponents, now):
        numbers = [pose.x, pose.y, pose.yaw, *offset, voltage, now]
        if opponents.keeper is not None:
            numbers += list(opponents.keeper)
        for obstacle in opponents.obstacles:
            numbers += list(obstacle)
        if len(offset) != 2 or not all(math.isfinite(float(v)) for v in numbers):
            return INVALID_INPUT, 'goal, sensors and opponents must be finite numbers'
        if pose.x <= 0:
            return INVALID_INPUT, ('goal behind the robot' if pose.x < 0 else
                                   'goal beside the robot (x = 0), not in front of it')
        if pose.to_goal(np.zeros(2))[0] <= 0:
            return INVALID_INPUT, ('the goal faces away from the robot (the robot is behind '
                                   'its line)')
        for reading, stamp, name in ((opponents.keeper, opponents.keeper_stamp, 'keeper'),
                                     (opponents.obstacles, opponents.obstacles_stamp,
                                      'obstacles')):
            if reading is not None and len(reading) and stamp != math.inf:
                age = now - stamp
                if not math.isfinite(stamp) or age > self.settings.max_age:
                    return STALE_OPPONENTS, (f'{name} reading {age:.2f} s old (older than '
                                             f'{self.settings.max_age:g} s)')
        return None

    def _targets(self, pose: GoalPose) -> np.ndarray:
        """Return the grid of target points in the mouth (heights, lateral, 3), base_link."""
        s, r = self.settings, self.robot.ball.radius
        half = self.goal.inner_width / 2 - r
        lateral = np.linspace(-half, half, s.lateral_targets + 2)[1:-1]
        heights = np.linspace(r, self.goal.inner_height - r, s.heights + 2)[1:-1]
        z, y = np.meshgrid(heights, lateral, indexing='ij')
        return pose.to_base(y, z)

    def candidates(self, pose: GoalPose, offset, voltage, opponents: Opponents):
        """Return the screened shots (module docstring, steps 1 and 2), best score first."""
        grid = self.grid(offset, voltage)
        targets = self._targets(pose)                                  # (I, J, 3)
        points, arcs, times = grid.points, grid.arcs, grid.times       # (D, L, M, 3), (D, L, M)
        found = []
        for j in range(targets.shape[1]):
            reach = float(np.hypot(*targets[0, j, 0:2]))
            at = _at_range(grid.ranges, reach)                               # (D, L) index, share
            if at is None:
                continue
            index, share, valid = at
            ahead = _sample(points, np.minimum(index + 1, times.size - 1))
            here = _sample(points, index)
            here = here + share[..., None] * (ahead - here)                 # (D, L, 3)
            z, arc, apex = here[..., 2], _sample(arcs, index), _sample(grid.highs, index)
            t = times[index] + share * (times[1] - times[0])
            bearing = np.arctan2(here[..., 1], here[..., 0])
            found += self._roots(grid, targets[:, j], z, arc, t, bearing, apex, valid)
        if not found:
            return []
        return self._screen(found, grid, pose, opponents)

    def _roots(self, grid, targets, z, arc, t, bearing, apex, valid):
        """
        Return the roots of the height at the targets' range along the lever, per duty cycle.

        ``targets`` (I, 3): one range and bearing, I heights. Each root is (duty, lever, k,
        branch, time, yaw, (d, l), f), target by target: between grid inputs (d, l) and
        (d, l + 1) at share f; ``lob`` where the apex of the arc it crosses on (before the
        crossing) is above the bar's lower edge less a ball radius, else ``flat``.
        """
        target = targets[0]
        h = z - targets[:, 2, None, None]                                   # (I, D, L)
        both = (valid[:, :-1] & valid[:, 1:] & (arc[:, :-1] == arc[:, 1:])
                & (arc[:, :-1] <= self.settings.max_bounces))
        crossing = both & (np.sign(h[..., :-1]) != np.sign(h[..., 1:]))
        i, d, lv = np.nonzero(crossing)
        f = h[i, d, lv] / (h[i, d, lv] - h[i, d, lv + 1])

        def across(a):                                    # (R,): between (d, l) and (d, l + 1)
            return (1 - f) * a[d, lv] + f * a[d, lv + 1]

        lever = across(grid.inputs[..., 1])
        yaw = math.atan2(target[1], target[0]) - across(bearing)
        lob = across(apex) > self.goal.inner_height - self.robot.ball.radius
        return [(duty, lever_r, int(k), LOB if high else FLAT, time, yaw_r, (int(dr), int(lr)),
                 share)
                for duty, lever_r, k, high, time, yaw_r, dr, lr, share in zip(
                    grid.inputs[d, lv, 0], lever, arc[d, lv], lob, across(t), yaw, d, lv, f)]

    def _screen(self, found, grid, pose, opponents):
        """Score each root's interpolated path; keep the best per (k, branch) and overall."""
        d, lv = np.array([r[6] for r in found]).T
        f = np.array([r[7] for r in found])[:, None, None]
        yaw = np.array([r[5] for r in found])
        points = (1 - f) * grid.points[d, lv] + f * grid.points[d, lv + 1]   # (C, M, 3)
        points = _turned(points, yaw)
        _, s, z, last, crossed = goal_model.first_crossing(grid.times, points, pose)
        r = self.robot.ball.radius
        margin = np.where(crossed, np.minimum(self.goal.inner_width / 2 - r - np.abs(s),
                                              self.goal.inner_height - r - z), -np.inf)
        margin = np.nan_to_num(margin, nan=-np.inf)
        margin = np.minimum(margin, self._opponent_margins(grid.times, points, opponents, last,
                                                           margin))
        t = np.array([r[4] for r in found])
        score = margin / np.maximum(t, 1e-3)
        order = np.argsort(-score, kind='stable')
        keep, seen = [], set()
        for c in order:                                   # the best of each (k, branch)
            kind = (found[c][2], found[c][3])
            if kind not in seen:
                seen.add(kind)
                keep.append(c)
        for c in order:
            if len(keep) >= max(self.settings.evaluated, len(seen)):
                break
            if c not in keep:
                keep.append(c)
        out = []
        for c in keep:
            duty, lever, k, branch, t_c, yaw_c = found[c][:6]
            target = tuple(pose.to_base(s[c], z[c]).tolist()) if crossed[c] else (math.nan,) * 3
            out.append(Candidate(target, k, branch, float(duty), float(lever),
                                 float(wrap_angle(yaw_c)), float(t_c), float(score[c]),
                                 grid_cell=(int(d[c]), int(lv[c]), float(f[c, 0, 0]))))
        return sorted(out, key=lambda c: -c.score)

    def _opponent_margins(self, times, points, opponents, last, within):
        """
        Return the smallest gap [m] of paths (C, M, 3) to the keeper's reach and obstacles.

        Gaps above ``within`` (C,) [m] may read inf (the screen's margins are below them).
        """
        r = self.robot.ball.radius
        points, last, within = points[:, None], last[:, None], within[:, None]   # own boxes
        margin = np.full(last.shape, np.inf)
        if opponents.keeper is not None:
            margin = np.minimum(margin, keeper_clearance(times, points, last, opponents.keeper,
                                                         self.keeper, r, within))
        for obstacle in opponents.obstacles:
            margin = np.minimum(margin, clearance(times, points, last, obstacle,
                                                  self.field_player.body_radius,
                                                  self.field_player.body_height, r,
                                                  within=within))
        return np.nan_to_num(margin[:, 0], nan=-np.inf)

    def outcomes(self, times, points, pose, opponents, end=None):
        """
        Return the outcome codes (...) and crossings s, z (...) of sampled paths (..., M, 3).

        ``end`` (...): each path is followed for its first ``end`` samples (default: all); one
        that has not crossed the line by then is short.
        """
        r = self.robot.ball.radius
        _, s, z, last, crossed = goal_model.first_crossing(times, points, pose)
        if end is not None:
            crossed = crossed & (last + 1 < end)
            last, s, z = (np.where(crossed, last, -1), np.where(crossed, s, np.nan),
                          np.where(crossed, z, np.nan))
        code = goal_model.mouth_outcome(s, z, crossed, self.goal, r)
        if opponents.keeper is not None:
            saved = keeper_touches(times, points, last, opponents.keeper, self.keeper, r)
            code = np.where(saved, goal_model.SAVED, code)
        for obstacle in opponents.obstacles:
            blocked = touches(times, points, last, obstacle, self.field_player.body_radius,
                              self.field_player.body_height, r)
            code = np.where(blocked, goal_model.BLOCKED, code)
        return code, s, z

    # -- the chance ----------------------------------------------------------------------------
    def evaluate(self, candidates, pose, offset, voltage, opponents, spread: KickSpread):
        """Return the candidates with their chance (module docstring, step 3)."""
        s = self.settings
        reduced = self._reduced(offset, voltage)
        u = np.array([[c.duty_cycle, c.lever_angle] for c in candidates])        # (C, 2)
        yaw = np.array([c.aim_yaw for c in candidates])
        until = min(s.horizon, max(c.time_of_arrival for c in candidates) + _LATE)
        draws = np.random.default_rng(s.seed).standard_normal((s.samples, 4))
        base = rotate(reduced.predict(u), yaw[:, None])                                   # (C, 9)
        if s.method == 'sampled':
            times = sample_times(until, s.step)
            paths = self._sampled(u, yaw, times, draws, offset, voltage, spread)
        else:
            if s.method == 'linear':
                times, nominal, slopes = self._grid_slopes(candidates, yaw, offset, voltage,
                                                           until)
            else:
                times = sample_times(until, s.step)
                nominal, slopes = self._flown_slopes(reduced, u, yaw, base, times)
            cov = self._input_covariance(reduced, u, yaw, base, offset, voltage, spread)
            delta = np.linalg.cholesky(cov + 1e-18 * np.eye(3)) @ draws[:, :3].T     # (C, 3, N)
            paths = (nominal[:, None] + (np.swapaxes(delta, 1, 2) @ slopes.reshape(
                len(u), 3, -1)).reshape(len(u), s.samples, times.size, 3))     # (C, N, M, 3)
        # Each candidate's draws up to shortly after its own arrival.
        end = np.minimum(np.searchsorted(times, [c.time_of_arrival + _LATE for c in candidates])
                         + 1, times.size)
        codes, cross_s, cross_z = self.outcomes(times, paths, pose, opponents, end[:, None])
        out = []
        for c, (candidate, code) in enumerate(zip(candidates, codes)):
            p = float(np.mean(code == goal_model.GOAL))
            counts = dict(zip(OUTCOMES, np.bincount(code, minlength=len(OUTCOMES)).tolist()))
            out.append(replace(candidate, chance=p,
                               chance_error=math.sqrt(max(p * (1 - p), 0.25 / s.samples)
                                                      / s.samples),
                               outcomes={k: v for k, v in counts.items() if v},
                               ball_state=base[c],
                               crossings=np.stack([cross_s[c], cross_z[c]], -1),
                               draw_outcomes=code))
        return out

    def _grid_slopes(self, candidates, yaw, offset, voltage, until):
        """
        Return the times (M,), paths (C, M, 3) and derivatives (C, 3, M, 3) from the grid paths.

        Each candidate's path is the quadratic through the three grid paths nearest it in the
        lever angle (on its row of duty cycles), its derivatives those of the quadratics in the
        lever and over three rows in the duty cycle; where one of those paths is on another arc
        when the candidate arrives (a bounce between them), linear between its two grid paths
        (as screened) and the central difference over the duty rows. The yaw's is the turn
        z x p. No path is flown.
        """
        grid = self.grid(offset, voltage)
        if any(c.grid_cell is None for c in candidates):
            raise ValueError("method 'linear' needs candidates from ShotChooser.candidates")
        m = min(int(np.searchsorted(grid.times, until)) + 1, grid.times.size)
        points = grid.points[:, :, :m]                                        # (D, L, M, 3)
        d, lv = (np.array([c.grid_cell[i] for c in candidates]) for i in (0, 1))
        f = np.array([c.grid_cell[2] for c in candidates])
        duty, lever = grid.inputs[:, 0, 0], grid.inputs[0, :, 1]
        # Quadratic in the lever and the duty through the three grid paths nearest, where all
        # three are on the candidate's arc when it arrives; else linear between its two.
        k = np.array([c.bounces for c in candidates])[:, None]
        arrival = np.clip(np.searchsorted(grid.times, [c.time_of_arrival for c in candidates])
                          - 1, 0, m - 1)
        first = np.clip(np.where(f < 0.5, lv - 1, lv), 0, lever.size - 3)
        row = np.clip(d - 1, 0, duty.size - 3)
        three = np.arange(3)
        bent = (np.all(grid.arcs[d[:, None], first[:, None] + three, arrival[:, None]] == k, -1)
                & np.all(grid.arcs[row[:, None] + three, lv[:, None], arrival[:, None]] == k, -1))
        first = np.where(bent, first, lv)
        x = np.where(bent, lv + f - first, f)[:, None, None]
        weights, by_lever = _quadratic(x)
        weights = [np.where(bent[:, None, None], w, v) for w, v in zip(weights, (1 - x, x, 0.0))]
        by_lever = [np.where(bent[:, None, None], w, v) for w, v in zip(by_lever, (-1, 1, 0.0))]
        _, by_duty = _quadratic((d - row)[:, None, None])

        def at(rows, w):
            return sum(wk * points[rows, np.minimum(first + k, lever.size - 1)]
                       for k, wk in enumerate(w))                           # (C, M, 3)

        nominal = _turned(at(d, weights), yaw)
        by_lever = at(d, by_lever) / (lever[1] - lever[0])
        low, high = np.maximum(d - 1, 0), np.minimum(d + 1, duty.size - 1)
        by_duty = np.where(bent[:, None, None],
                           sum(wk * at(row + k, weights) for k, wk in enumerate(by_duty))
                           / (duty[1] - duty[0]),
                           (at(high, weights) - at(low, weights))
                           / (duty[high] - duty[low])[:, None, None])
        turn = np.stack([-nominal[..., 1], nominal[..., 0], np.zeros(nominal.shape[:2])], -1)
        return (grid.times[:m], nominal,
                np.stack([_turned(by_duty, yaw), _turned(by_lever, yaw), turn], 1))

    def _flown_slopes(self, reduced, u, yaw, base, times):
        """Return the paths (C, M, 3) and derivatives (C, 3, M, 3), flown (finite differences)."""
        shifted = np.concatenate([base] + [rotate(reduced.predict(u + step), yaw[:, None])
                                           for step in (np.array([_STEPS[0], 0.0]),
                                                        np.array([0.0, _STEPS[1]]))])
        paths = sample_paths(shifted, self.robot.ball, times)[..., 0:3]
        paths = paths.reshape(3, len(u), times.size, 3)
        nominal = paths[0]
        turn = np.stack([-nominal[..., 1], nominal[..., 0], np.zeros(nominal.shape[:2])], -1)
        return nominal, np.stack([(paths[1] - nominal) / _STEPS[0],
                                  (paths[2] - nominal) / _STEPS[1], turn], 1)

    def _input_covariance(self, reduced, u, yaw, base, offset, voltage, spread):
        """
        Return the spread as a covariance (C, 3, 3) of (duty, lever, yaw) equivalents.

        The launch velocity's derivatives in (duty, lever, yaw) J (C, 3, 3): the reduced map's
        analytic Jacobian and the turn's v x z. A velocity error (the voltage's, through the full
        static map's derivative in it, and the residuals') is the change A = J^-1 of the inputs
        that gives it to first order (launch position and spin left out); the lever's spread
        is its own.
        """
        jac = rotate(np.moveaxis(reduced.jacobian(u), -1, -2), yaw[:, None, None])[..., 3:6]
        turn = np.stack([-base[:, 4], base[:, 3], np.zeros(len(u))], axis=-1)
        jac = np.concatenate([np.moveaxis(jac, -1, -2), turn[..., None]], axis=-1)  # (C, 3, 3)
        full = np.column_stack([u, np.tile(offset, (len(u), 1)), np.full(len(u), voltage)])
        step = np.array([0, 0, 0, 0, _VOLTAGE_STEP])
        dv = rotate((self.static_map.predict(full + step) - self.static_map.predict(full - step))
                    / (2 * _VOLTAGE_STEP), yaw[:, None])[:, 3:6]
        heading = np.arctan2(base[:, 4], base[:, 3])
        c, s = np.cos(heading), np.sin(heading)
        zero, one = np.zeros_like(c), np.ones_like(c)
        frame = np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1),
                          np.stack([zero, zero, one], -1)], -2)                     # (C, 3, 3)
        velocity_cov = (frame @ spread.velocity_covariance @ np.swapaxes(frame, -1, -2)
                        + spread.capacitor_voltage_sd ** 2 * dv[:, :, None] * dv[:, None, :])
        inverse = np.linalg.pinv(jac)
        cov = inverse @ velocity_cov @ np.swapaxes(inverse, -1, -2)
        cov[:, 1, 1] += spread.lever_angle_sd ** 2
        return cov

    def _sampled(self, u, yaw, times, draws, offset, voltage, spread):
        """Brute force: each draw's own lever angle, voltage and launch velocity, flown."""
        n = draws.shape[0]
        q0 = np.empty((len(u), n, 9))
        for i in range(n):
            lever = u[:, 1] + spread.lever_angle_sd * draws[i, 0]
            reduced = self._reduced(offset, voltage + spread.capacitor_voltage_sd * draws[i, 1])
            q0[:, i] = reduced.predict(np.column_stack([u[:, 0], lever]))
        heading = np.arctan2(q0[..., 4], q0[..., 3])
        kick = np.random.default_rng(self.settings.seed + 1).multivariate_normal(
            np.zeros(3), spread.velocity_covariance, size=n)
        c, s = np.cos(heading), np.sin(heading)
        q0[..., 3] += c * kick[:, 0] - s * kick[:, 1]
        q0[..., 4] += s * kick[:, 0] + c * kick[:, 1]
        q0[..., 5] += kick[:, 2]
        return sample_paths(rotate(q0, yaw[:, None, None]), self.robot.ball, times)[..., 0:3]


def _arc_counts(states) -> np.ndarray:
    """Count the bounces before each sample (..., M) from the sign changes of v_z upwards."""
    vz = states[..., 5]
    bounced = (vz[..., 1:] > 0) & (vz[..., :-1] < 0)
    return np.concatenate([np.zeros(vz.shape[:-1] + (1,), dtype=int),
                           np.cumsum(bounced, axis=-1)], axis=-1)


def _at_range(ranges, reach):
    """Return the sample index before each path first reaches ``reach`` and the share past it."""
    beyond = ranges >= reach
    valid = beyond.any(-1) & ~beyond[..., 0]
    if not valid.any():
        return None
    after = np.argmax(beyond, axis=-1)
    index = np.maximum(after - 1, 0)
    r0, r1 = _sample(ranges, index), _sample(ranges, after)
    share = np.where(valid, (reach - r0) / np.where(r1 > r0, r1 - r0, 1.0), 0.0)
    return index, share, valid


def _sample(values, index):
    """Return values (D, L, M, ...) at the sample index (D, L) of each grid path."""
    return values[np.arange(index.shape[0])[:, None], np.arange(index.shape[1]), index]


def _quadratic(x):
    """Return the weights of three equally spaced values at 0, 1, 2 and of their slope, at x."""
    return ([(x - 1) * (x - 2) / 2, -x * (x - 2), x * (x - 1) / 2],
            [(2 * x - 3) / 2, 2 - 2 * x, (2 * x - 1) / 2])


def _turned(points, yaw):
    """Points (C, M, 3) turned by yaw (C,) about the z axis through the robot centre."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    out = points.copy()
    out[..., 0] = c * points[..., 0] - s * points[..., 1]
    out[..., 1] = s * points[..., 0] + c * points[..., 1]
    return out
