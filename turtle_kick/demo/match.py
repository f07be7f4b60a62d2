"""
The ``match`` demo: three strategies at a defended goal, in a world that differs from the model.

ROS-free (the same truth classes the nodes wire: :class:`~turtle_kick.app.simulated_robot.
SimulatedRobot` as kicker_sim, :mod:`turtle_kick.app.opponents_world` as opponents_sim, the
:class:`~turtle_kick.app.planner.Planner`, :class:`~turtle_kick.app.shooting.ShotChooser`
and :class:`~turtle_kick.app.goal_shot.GoalShots` as kick_planner), so that 200 scenarios x 3
strategies run in minutes; the scenario distribution, the world and the statistics are
stated in doc/shooting.md (section "The match demo"). ``turtle-kick demo --settings match
[--scenarios 200] [--seed 0] [--no-learning]`` runs it (:mod:`turtle_kick.cli.demo`) and writes
the table, a reliability plot and goal views.
"""
from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path

import numpy as np
from scipy.stats import binomtest
from turtle_kick.analysis.goal_view import goal_view
from turtle_kick.analysis.plots import reliability_figure
from turtle_kick.app.goal_shot import GoalShots
from turtle_kick.app.learning import FiredShot, LearnSettings, ShotLearner
from turtle_kick.app.opponents_world import (
    BEHAVIOURS, draw_keeper, keeper_start, KeeperSpread, shot_outcome)
from turtle_kick.app.planner import Planner, PlannerSettings
from turtle_kick.app.shooting import KickSpread, ShootSettings, ShotChooser
from turtle_kick.app.simulated_robot import RobotErrors, SimulatedRobot
from turtle_kick.files.field_config import load_goal, load_opponents, load_spread
from turtle_kick.files.robot_config import load_robot
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation.observations import ObservationModel, observe
from turtle_kick.model.map.online_correction import OnlineCorrection
from turtle_kick.model.shooting.goal import GoalPose, OUTCOMES
from turtle_kick.model.shooting.paths import sample_times

STRATEGIES = ('centre', 'free-interval', 'score')
NO_SHOT = 'no_shot'
COUNTED = OUTCOMES + (NO_SHOT,)
#: The world: the truth robot, a ball in air on turf, the capacitor charged 2 % low with a 2 %
#: spread per recharge (392 +- 3 x 7.8 V stays inside the static map's 340-420 V).
WORLD_ROBOT, WORLD_BALL = 'robot_truth_example.yaml', 'ball.yaml'
CAPACITOR_ERROR, CAPACITOR_SPREAD = -0.02, 0.02
#: The baselines' target height [m] and the truth flight's sample step [s] and length [s].
BASELINE_HEIGHT, FLIGHT_STEP, FLIGHT_TIME = 0.5, 0.005, 3.0
#: The camera that sees each shot's flight for the learning: kicker_sim's default one (50 Hz,
#: 1.5 cm RMS, twice that along the viewing ray, 0.75 m above the robot centre).
CAMERA = ObservationModel()
#: Entropy word of the camera's random stream, apart from the world's other draws.
CAMERA_STREAM = 12
#: Goal views drawn: the first shot of ``score`` with each of these outcomes.
VIEWED = ('goal', 'saved', 'blocked', 'wide', 'post')


@dataclass(frozen=True)
class Scenario:
    """One scenario in the shooter's base_link: the goal, the keeper and the defenders."""

    pose: GoalPose
    behaviour: str
    keeper_at: tuple[float, float]
    defenders: tuple[tuple[float, float], ...]
    distance: float
    bearing: float
    advance: float = 0.0          # m: how far an advancing keeper comes out


def draw_scenario(seed: int, index: int, spread: KeeperSpread) -> tuple[Scenario, int]:
    """Return scenario ``index`` (doc/shooting.md) and the seed of its world's draws."""
    rng = np.random.default_rng([seed, index])
    r, phi = rng.uniform(3.0, 9.0), math.radians(rng.uniform(-45.0, 45.0))
    behaviour = BEHAVIOURS[rng.integers(3)]
    advance = rng.uniform(1.0, 2.5)
    # The goal frame: the mouth's centre at the origin, the field along +x; the shooter at
    # r (cos phi, sin phi) facing the goal centre. base_link = that frame turned and moved.
    shooter = r * np.array([math.cos(phi), math.sin(phi)])
    heading = math.atan2(-shooter[1], -shooter[0])
    c, s = math.cos(heading), math.sin(heading)

    def to_base(xy):
        d = np.asarray(xy, dtype=float) - shooter
        return (c * d[0] + s * d[1], -s * d[0] + c * d[1])
    centre = to_base((0.0, 0.0))
    pose = GoalPose(centre[0], centre[1], math.atan2(math.sin(-heading), math.cos(-heading)))
    keeper = keeper_start(pose, (0.0, 0.0), behaviour, advance, spread, rng)
    defenders = []
    for _ in range(int(rng.integers(3))):
        share, across = rng.uniform(0.3, 0.8), rng.normal(0.0, 0.5)
        along = np.array(centre) * share
        normal = np.array([-centre[1], centre[0]]) / r
        defenders.append(tuple(float(v) for v in along + across * normal))
    return (Scenario(pose, behaviour, (float(keeper[0]), float(keeper[1])), tuple(defenders),
                     r, math.degrees(phi), advance), int(rng.integers(2 ** 31 - 1)))


def free_interval_target(scenario: Scenario, goal, keeper, player, ball_radius) -> tuple:
    """Return the middle of the widest free interval of the goal line seen from the ball."""
    pose = scenario.pose
    half = goal.inner_width / 2 - ball_radius
    s_line = np.linspace(-half, half, 401)
    points = pose.to_base(s_line, np.zeros_like(s_line))[:, 0:2]
    free = np.ones(s_line.size, dtype=bool)
    blockers = [(scenario.keeper_at, keeper.body_radius + keeper.frame_extension)]
    blockers += [(xy, player.body_radius) for xy in scenario.defenders]
    for xy, radius in blockers:
        xy = np.asarray(xy)
        # the distance from the blocker to the ray from the ball (origin) to each line point
        share = np.clip(points @ xy / np.sum(points * points, axis=1), 0.0, 1.0)
        gap = np.linalg.norm(points * share[:, None] - xy, axis=1)
        free &= gap > radius + ball_radius
    if not free.any():
        return tuple(pose.to_base(0.0, BASELINE_HEIGHT))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], free.astype(int), [0]])))
    starts, ends = edges[0::2], edges[1::2] - 1
    widest = int(np.argmax(s_line[ends] - s_line[starts]))
    middle = 0.5 * (s_line[starts[widest]] + s_line[ends[widest]])
    return tuple(float(v) for v in pose.to_base(middle, BASELINE_HEIGHT))


class Match:
    """The robot's model (planner, chooser) and the world (truth robot, opponents)."""

    def __init__(self, spread: KeeperSpread = KeeperSpread(), learn: bool = True):
        static_map, self.robot = load_checked_map(None, 'robot.yaml', 'ball.yaml')
        self.world_robot = load_robot(WORLD_ROBOT, WORLD_BALL)
        self.goal = load_goal()
        self.keeper, self.player = load_opponents()
        self.spread = spread
        self.planner = Planner(static_map, self.robot, settings=PlannerSettings())
        self.chooser = ShotChooser(static_map, self.robot, self.goal, self.keeper, self.player,
                                   KickSpread.configured(load_spread()),
                                   ShootSettings(min_chance=0.0))
        self.goal_shots = GoalShots(self.planner, self.chooser)
        self.times = sample_times(FLIGHT_TIME, FLIGHT_STEP)
        # As kick_planner's default (learn: true): each strategy's robot learns its own online
        # correction from its own shots' observed flights.
        self.learners = {name: ShotLearner(static_map, self.robot.ball,
                                           OnlineCorrection.for_map(static_map), LearnSettings())
                         for name in STRATEGIES} if learn else {}
        self.clock = 0.0         # s: the planner's time, on across the plays
        self.last_view = None    # (goal pose, opponents, chosen shot) of the last score shot

    def play(self, scenario: Scenario, world_seed: int, strategy: str) -> dict:
        """Play one strategy on one scenario; return its outcome and prediction."""
        sim = SimulatedRobot(self.world_robot, RobotErrors(
            lever_time_constant=0.0, capacitor_voltage_error=CAPACITOR_ERROR,
            capacitor_spread=CAPACITOR_SPREAD, seed=world_seed), 0.0)
        rng = np.random.default_rng(world_seed)
        truth_keeper = draw_keeper(self.keeper, self.spread, rng)
        self.clock += 10.0
        now = self.clock
        sim.updated = now
        self._sense(sim, now)
        learner = self.learners.get(strategy)
        residuals = None
        if learner is not None:                  # the correction and misses of its own shots
            self.planner.set_correction(learner.correction.coefficients())
            residuals = learner.correction.misses
        chance = None
        if strategy == 'score':                  # kick_planner's kick/goal request
            self.goal_shots.set_keeper(scenario.keeper_at, now)
            self.goal_shots.set_obstacles(scenario.defenders, now)
            plan = self.goal_shots.request(scenario.pose, now, residuals)
            decision = self.goal_shots.decision
            if decision is None or not decision.shoot:
                return {'outcome': NO_SHOT, 'chance': getattr(decision, 'best_chance', None),
                        'reason': plan.reason}
            chosen, chance = decision.chosen, decision.chosen.chance
            self.last_view = (scenario.pose, self.goal_shots.opponents(), chosen)
        else:
            target = (tuple(float(v) for v in scenario.pose.to_base(0.0, BASELINE_HEIGHT))
                      if strategy == 'centre' else free_interval_target(
                          scenario, self.goal, self.keeper, self.player, self.robot.ball.radius))
            plan = self.planner.plan(target, 0, now)
        if not plan.reachable:
            return {'outcome': NO_SHOT, 'chance': chance, 'reason': plan.reason}
        sim.command_lever(plan.lever_angle, now)
        for wait in np.arange(1, 21) * 0.005:   # an instant lever, read at 200 Hz
            self._sense(sim, now + wait)
        now += 0.1
        refined = self.planner.refine(plan, now)
        if not refined.reachable:
            return {'outcome': NO_SHOT, 'chance': chance, 'reason': refined.reason}
        sim.aim_yaw = refined.aim_yaw
        shot = sim.kick(float(np.clip(refined.duty_cycle, 0.0, 1.0)), now)
        points = ball_path(shot.ball_state, self.world_robot.ball).states_at(
            self.times, interpolate=True)[:, 0:3]
        result = shot_outcome(self.times, points, scenario.pose, self.goal,
                              self.world_robot.ball.radius, truth_keeper, scenario.keeper_at,
                              self.player, scenario.defenders)
        out = {'outcome': result.outcome, 'chance': chance, 'target': list(refined.target),
               'bounces': refined.bounces}
        if learner is not None:
            out['learned'] = self._learn(learner, refined, shot, world_seed)
        if strategy == 'score':
            out['spread'] = decision.spread_source
        return out

    def _learn(self, learner: ShotLearner, fired, shot, world_seed: int) -> bool:
        """
        Learn from the shot's flight as the camera sees it; return whether it was applied.

        As kick_planner: the fired plan's inputs (the duty cycle, the measured lever angle,
        ball offset and voltage) and aim yaw, the track of :data:`CAMERA` (times from the kick,
        positions in base_link before the turn).
        """
        track = observe(ball_path(shot.ball_state, self.world_robot.ball), CAMERA,
                        np.random.default_rng([world_seed, CAMERA_STREAM]))
        inputs = (shot.duty_cycle, fired.lever_angle, *fired.ball_offset,
                  fired.capacitor_voltage)
        return learner.learn(FiredShot(inputs, 0.0, fired.aim_yaw), track.times,
                             track.positions).applied

    def _sense(self, sim: SimulatedRobot, now: float) -> None:
        """Hand the planner the simulated robot's sensor readings at ``now``."""
        self.planner.set_potentiometers(*sim.potentiometer_readings(), now)
        self.planner.set_capacitor_voltage(sim.capacitor_voltage(now), now)
        self.planner.set_lever_angle(sim.lever_reading(now), now)


def mcnemar(a_goals, b_goals) -> dict:
    """Return McNemar's exact test of paired goal flags: the discordant pairs, two-sided p."""
    a, b = np.asarray(a_goals, bool), np.asarray(b_goals, bool)
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(b & ~a))
    p = binomtest(only_a, only_a + only_b, 0.5).pvalue if only_a + only_b else 1.0
    return {'only_first': only_a, 'only_second': only_b, 'p_value': float(p)}


def summarise(results: dict) -> dict:
    """Return the table, the paired test and the reliability of ``score`` (doc/shooting.md)."""
    table = {name: {o: sum(r['outcome'] == o for r in rs) for o in COUNTED}
             for name, rs in results.items()}
    goals = {name: [r['outcome'] == 'goal' for r in rs] for name, rs in results.items()}
    better = max(('centre', 'free-interval'), key=lambda n: sum(goals[n]))
    scored = [r for r in results['score'] if r['chance'] is not None]
    predicted = np.array([r['chance'] for r in scored], dtype=float)
    observed = np.array([r['outcome'] == 'goal' for r in scored], dtype=float)
    rate = float(observed.mean()) if observed.size else math.nan
    bins = np.clip((predicted * 5).astype(int), 0, 4)
    return {
        'table': table, 'better_baseline': better,
        'learned': {name: sum(bool(r.get('learned')) for r in rs) for name, rs in results.items()},
        'from_residuals': sum(r.get('spread', '').startswith('the residuals') for r in scored),
        'ratio': sum(goals['score']) / max(sum(goals[better]), 1),
        'mcnemar': mcnemar(goals['score'], goals[better]),
        'mean_predicted': float(predicted.mean()) if predicted.size else math.nan,
        'observed_rate': rate,
        'brier': float(np.mean((predicted - observed) ** 2)) if predicted.size else math.nan,
        'brier_constant': float(np.mean((rate - observed) ** 2)) if predicted.size else math.nan,
        'below_min_chance': int(np.sum(predicted < ShootSettings.min_chance)),
        'reliability': [{'bin': f'{b / 5:.1f}-{(b + 1) / 5:.1f}', 'n': int(np.sum(bins == b)),
                         'predicted': float(predicted[bins == b].mean()),
                         'observed': float(observed[bins == b].mean())}
                        for b in range(5) if np.any(bins == b)],
    }


def run(scenarios: int, seed: int, progress=None, output_dir: Path | None = None,
        learn: bool = True) -> dict:
    """
    Play ``scenarios`` scenarios x the three strategies; return the results and summary.

    ``learn``: each strategy's robot learns from its shots (:class:`Match`). With
    ``output_dir``: also write ``match_summary.json`` (everything returned), the reliability
    plot of ``score`` and a goal view of its first shot of each outcome in :data:`VIEWED`;
    their paths are under ``files``.
    """
    match = Match(learn=learn)
    results = {name: [] for name in STRATEGIES}
    drawn, views = [], {}
    for index in range(scenarios):
        scenario, world_seed = draw_scenario(seed, index, match.spread)
        drawn.append({'distance': scenario.distance, 'bearing': scenario.bearing,
                      'behaviour': scenario.behaviour, 'defenders': len(scenario.defenders)})
        for name in STRATEGIES:
            results[name].append(match.play(scenario, world_seed, name))
        outcome = results['score'][-1]['outcome']
        if outcome in VIEWED and outcome not in views:    # it shot: its view is this one
            views[outcome] = (index, *match.last_view)
        if progress is not None:
            progress(index)
    out = {'scenarios': drawn, 'results': results, 'summary': summarise(results)}
    if output_dir is not None:
        out['files'] = _write(out, views, match, Path(output_dir), seed)
    return out


def _write(out: dict, views: dict, match: Match, output: Path, seed: int) -> dict:
    """Write the summary JSON, the reliability plot and the goal views; return their paths."""
    output.mkdir(parents=True, exist_ok=True)
    shots = [r for r in out['results']['score'] if r['chance'] is not None]
    files = {'reliability': str(reliability_figure(
        output / 'match_reliability.png', [r['chance'] for r in shots],
        [r['outcome'] == 'goal' for r in shots],
        title=f'score: predicted chance against goals ({len(shots)} scenarios, seed {seed})'))}
    for outcome in VIEWED:
        if outcome in views:
            index, pose, opponents, shot = views[outcome]
            files[f'view_{outcome}'] = str(goal_view(
                output / f'match_view_{outcome}.png', match.chooser, pose, opponents, shot,
                True, title=f'scenario {index}: {outcome} (truth); chose {shot.branch}, '
                            f'{shot.bounces} bounce(s), chance {shot.chance:.2f}'))
    files['summary'] = str(output / 'match_summary.json')
    (output / 'match_summary.json').write_text(json.dumps({**out, 'files': files}, indent=1,
                                                          default=float))
    return files


def report(summary: dict) -> str:
    """Return the summary as text: the table, the test, the reliability."""
    lines = ['strategy       ' + ' '.join(f'{o:>7}' for o in COUNTED)]
    for name, row in summary['table'].items():
        lines.append(f'{name:<14} ' + ' '.join(f'{row[o]:>7}' for o in COUNTED))
    m = summary['mcnemar']
    lines += [f"score / {summary['better_baseline']}: {summary['ratio']:.2f} x the goals; "
              f"McNemar: {m['only_first']} goals only by score, {m['only_second']} only by "
              f"{summary['better_baseline']}, p = {m['p_value']:.2g}",
              f"score: mean predicted chance {summary['mean_predicted']:.3f}, observed goal rate "
              f"{summary['observed_rate']:.3f}; Brier {summary['brier']:.3f} vs constant "
              f"{summary['brier_constant']:.3f}; {summary['below_min_chance']} below 0.3"]
    learned = summary['learned']
    if any(learned.values()):
        lines.append('learned from ' + ', '.join(f'{n} shots of {name}' for name, n in
                                                 learned.items())
                     + f"; score's spread from the residuals in {summary['from_residuals']} "
                       'decisions, else configured')
    for b in summary['reliability']:
        lines.append(f"  chance {b['bin']}: n {b['n']:>3}, predicted {b['predicted']:.2f}, "
                     f"observed {b['observed']:.2f}")
    return '\n'.join(lines)
