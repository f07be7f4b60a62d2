"""
The paper's shooting experiment (section V-B) in simulation, end to end over DDS.

For each noise setting, :func:`run` starts ``kicker_sim`` and ``kick_planner`` as separate
processes (the installed executables, the shipped ``config/*.yaml`` plus the setting's ``-p``
overrides) in a namespace of their own, shoots ``shots`` times at each target through a client
node (:mod:`turtle_kick.demo.client`), stops both with SIGINT and checks they exit with 0. DDS
stays on this machine: the environment gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (unless
set), a domain id of its own and a ``ROS_LOG_DIR``, all before rclpy is imported.

The physics is all in the nodes; this module only orchestrates, counts and draws: the Table-I
style statistics (:mod:`turtle_kick.analysis.shot_analysis`) and the Fig. 10/12 style PNGs
(:mod:`turtle_kick.analysis.plots`).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
import json
import math
import os
from pathlib import Path
import shutil
import tempfile
import time

import numpy as np
from tqdm import tqdm
from turtle_kick.analysis import plots
from turtle_kick.analysis.learning_plot import learning_curve_figure
from turtle_kick.analysis.shot_analysis import (
    bounces_before, sampled_bounces, table, target_stats, TargetStats,
)
from turtle_kick.files.config import config_dir, load_section
from turtle_kick.files.jsonable import to_jsonable
from turtle_kick.model.ball import Ball
from turtle_kick.nodes.processes import NodeProcess, start_node

#: Targets (base_link, ball centre) by the number of bounces before them. 0: the paper's twelve
#: (section V-B, Table I). 1 and 2: the same experiment after bounces. The ball rises to
#: eps_z^2 = 0.71 of its height after each bounce, so these are lower and farther; they are
#: where the planner reaches the target after that many bounces both for the commanded lever
#: angle and, re-solving, for one 2 degrees lower at 358-400 V (the paper-compensated setting).
TARGETS = {
    0: [(x, 0.0, z) for x in (3.5, 4.5, 5.5, 6.5) for z in (0.551, 1.008, 1.510)],
    1: [(x, 0.0, z) for x in (4.0, 5.0, 6.0) for z in (0.4, 0.5)],
    2: [(x, 0.0, z) for x in (7.0, 8.0, 9.0) for z in (0.3, 0.5)],
}

#: The two error sources section V-B blames for the bias of Fig. 12, at a plausible size:
#: the lever settles 2 degrees below its command ("bad controller performance", here a lever
#: sagging under its weight; alone it puts the impact 3-10 cm high, the size of the paper's
#: biases) and the capacitor charges 5 % low with a 2 % spread per recharge (the paper: the
#: voltage "varies between shots"; -5 % alone puts the impact 5-30 cm low, more with distance).
#: 380 +- 3 x 7.6 V stays inside the static map's 340-420 V, and the compensated planner still
#: reaches every target at either end (a lever 2 degrees *above* its command would need more
#: than the full duty cycle for some of them below ~375 V).
PAPER_ERRORS = {'lever_error': -math.radians(2.0), 'capacitor_voltage_error': -0.05,
                'capacitor_spread': 0.02}
#: Demo timing, not the robot's: an instant lever (which also makes the lever angle at the fire
#: independent of timing, so that a seed repeats a run), a 2 ms recharge and a 50 ms cooldown,
#: so that a shot takes ~0.1 s instead of the real ~2 s.
FAST_SIM = {'lever_time_constant': 0.0, 'recharge_time_constant': 0.002}
FAST_PLANNER = {'cooldown': 0.05, 'settle_time': 0.02, 'check_rate': 500.0,
                # the paper's experiment, without online learning (its own settings below)
                'learn': False}
#: The paper's experiment runs in the paper's world and model (no air, concrete: the targets
#: after bounces are laid out for its eps_z); the air settings below override it.
PAPER_BALL = {'ball_file': 'ball_paper.yaml'}


@dataclass(frozen=True)
class Setting:
    """One noise setting: kicker_sim's errors and kick_planner's overrides."""

    description: str
    sim: dict = field(default_factory=dict)
    planner: dict = field(default_factory=dict)
    #: True: ``--shots`` shots in all, at the targets in turn (the learning experiment), and
    #: the per-target results (Table I, impacts) are over the last 50 of them;
    #: False: ``--shots`` shots at each target, one target after the other.
    in_turn: bool = False


SETTINGS = {
    'ideal': Setting('no errors: what the static map and the planner alone give'),
    'paper': Setting('lever 2 deg below its command, capacitor 5 % low +- 2 %; the planner fires '
                     'the duty cycle it planned for the commanded lever angle and the nominal '
                     'voltage, as the paper did', PAPER_ERRORS, {'compensate': False}),
    'paper-compensated': Setting('the same errors; the planner re-solves the duty cycle for the '
                                 'measured lever angle and capacitor voltage', PAPER_ERRORS),
    # In air (doc/air.md): the world is a ball in real air on FIFA turf (ball.yaml) in both; the
    # planner flies the paper's model (no air, concrete) or the air model.
    'paper-model-on-turf': Setting('kicker_sim flies a ball in real air on FIFA turf '
                                   '(ball.yaml); the planner flies the model of the paper (no '
                                   'air, concrete: ball_paper.yaml)', {'ball_file': 'ball.yaml'},
                                   {'ball_file': 'ball_paper.yaml'}),
    'air-model-on-turf': Setting('the same world; the planner flies the air model (ball.yaml)',
                                 {'ball_file': 'ball.yaml'}, {'ball_file': 'ball.yaml'}),
}
#: The learning experiment: kicker_sim flies the truth robot of config/robot_truth_example.yaml
#: (coil 5 % weaker, the handler pushing the ball sideways, ...) whose coil weakens by another
#: 0.03 % per shot and whose lever error wanders (seeded random walk, 0.02 degrees per shot);
#: a ball in real air on FIFA turf (ball.yaml) in both nodes; its camera sees every shot (50 Hz,
#: 1.5 cm). The planner starts from the shipped map, which
#: knows nothing of this. It learns across each track's first bounce too (its ball file is the
#: world's, as after ``calibrate --fit ball``: ~0.6 times the velocity error of the first arc);
#: the cooldown leaves the learning window (1.4 s) and the estimate (~0.3 s) time before the next.
LEARNING_SIM = {'robot_file': 'robot_truth_example.yaml', 'coil_drift': -0.0003,
                'lever_wander': 0.00035, 'ball_file': 'ball.yaml'}
LEARNING_PLANNER = {'cooldown': 2.0, 'learn_window': 1.4, 'learn_through_bounce': True,
                    'settle_timeout': 2.0, 'ball_file': 'ball.yaml'}
SETTINGS['learning'] = Setting(
    'truth robot (robot_truth_example.yaml) drifting over the shots; the planner learns a '
    'correction of the map from each observed shot', LEARNING_SIM,
    {**LEARNING_PLANNER, 'learn': True}, in_turn=True)
SETTINGS['no-learning'] = Setting(
    'the same truth robot and drift; the planner keeps the shipped map', LEARNING_SIM,
    {**LEARNING_PLANNER, 'learn': False}, in_turn=True)
#: The same, and the coil loses another 10 % at shot 50 (a broken winding): a step of the world
#: that learning must follow within a few shots.
STEP_SIM = {**LEARNING_SIM, 'coil_step': -0.1, 'coil_step_shot': 50}
SETTINGS['learning-step'] = Setting(
    'the learning setting, and the coil loses 10 % at shot 50', STEP_SIM,
    {**LEARNING_PLANNER, 'learn': True}, in_turn=True)
SETTINGS['no-learning-step'] = Setting(
    'the same truth robot, drift and step; the planner keeps the shipped map', STEP_SIM,
    {**LEARNING_PLANNER, 'learn': False}, in_turn=True)
#: Shooting on the move (doc/moving.md): kicker_sim's robot drives with a constant twist (v_x, v_y
#: [m/s] in base_link, omega [rad/s]) the whole time; each target is given in base_link at its
#: stamp. ``on-the-move-<motion>`` plans and fires with the odometry (use_odometry), and
#: ``on-the-move-<motion>-standing`` as a standing robot would (the contrast). The planner stamps
#: its fire (stamp_fire): kicker_sim kicks MOVING_FIRE_DELAY after the decision, the instant the
#: fire was solved for, instead of when the command arrives (3-12 ms after it, localhost DDS
#: under load: the spread of a turning robot's misses without the stamp).
MOVING_FIRE_DELAY = 0.02
MOTIONS = {'forward-1': (1.0, 0.0, 0.0), 'forward-3': (3.0, 0.0, 0.0),
           'sideways-3': (0.0, 3.0, 0.0), 'diagonal-3': (2.12, -2.12, 0.0),
           'turning-2': (0.0, 0.0, 2.0), 'arc-2': (2.0, 0.0, -2.0)}
for _motion, (_vx, _vy, _omega) in MOTIONS.items():
    _drive = {'drive': True, 'twist_x': _vx, 'twist_y': _vy, 'twist_yaw': _omega}
    SETTINGS[f'on-the-move-{_motion}'] = Setting(
        f'the robot drives at {_vx:g}, {_vy:g} m/s, {_omega:g} rad/s; the planner plans and fires '
        'for its odometry', _drive,
        {'use_odometry': True, 'fire_latency': MOVING_FIRE_DELAY, 'stamp_fire': True})
    SETTINGS[f'on-the-move-{_motion}-standing'] = Setting(
        'the same motion; the planner fires as for a standing robot', _drive,
        {'use_odometry': False})
#: ``--settings on-the-move``: all of them.
ON_THE_MOVE = tuple(name for name in SETTINGS if name.startswith('on-the-move-'))
#: Names that stand for several settings.
GROUPS = {'on-the-move': ON_THE_MOVE}
#: Table I of an in-turn setting is over its last shots.
TABLE_LAST = 50
#: Height [m] above the ball's radius within which the lowest sample of a sampled path is a
#: bounce: kicker_sim's 100 samples of a path drop up to a few centimetres near the floor.
BOUNCE_FLOOR = 0.1
DEFAULT_SETTINGS = ('paper', 'paper-compensated')
#: The settings that compare the paper's model with the air model (doc/air.md).
AIR_SETTINGS = ('paper-model-on-turf', 'air-model-on-turf')
DEFAULT_OUTPUT = Path('turtle_kick_demo')


class DemoSetupError(ValueError):
    """The installed nodes lack a parameter the demo needs (the message names it)."""


class DemoError(RuntimeError):
    """A node failed, or did not answer; the message holds the tails of the node logs."""


@dataclass(frozen=True)
class Options:
    """What ``turtle-kick demo`` was asked for (see its --help)."""

    settings: tuple[str, ...] = DEFAULT_SETTINGS
    shots: int = 20
    bounces: int = 0
    seed: int = 0
    output_dir: Path = DEFAULT_OUTPUT


def isolate_dds() -> Path | None:
    """
    Keep DDS on this machine and on a domain of its own.

    The domain is ``TURTLE_KICK_DEMO_DOMAIN_ID`` if set (a test run that runs demos side by
    side gives each its own), else one from the process id that is not the caller's
    ``ROS_DOMAIN_ID``. Returns the ROS log directory it created (None if the user set
    ROS_LOG_DIR). Must run before rclpy is imported: the node processes inherit the
    environment.
    """
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    theirs = os.environ.get('ROS_DOMAIN_ID')
    domain = 1 + os.getpid() % 100
    os.environ['ROS_DOMAIN_ID'] = os.environ.get(
        'TURTLE_KICK_DEMO_DOMAIN_ID', str(domain + 1 if str(domain) == theirs else domain))
    if 'ROS_LOG_DIR' in os.environ:
        return None
    os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='turtle_kick_demo_log_')
    return Path(os.environ['ROS_LOG_DIR'])


def node_parameters(name: str, options: Options) -> dict:
    """
    Return the ``-p`` overrides of both nodes for setting ``name``.

    The result is {node: {parameter: value}}.
    """
    setting = SETTINGS[name]
    planner = {**PAPER_BALL, **FAST_PLANNER, **setting.planner, 'bounces': options.bounces,
               'shot_log_dir': str(Path(options.output_dir).resolve() / 'shots' / name)}
    if planner.get('learn'):          # a correction of this run only, next to its results
        planner['correction_file'] = str(Path(options.output_dir).resolve()
                                         / f'correction_{name}.json')
    return {'kick_planner': planner,
            'kicker_sim': {**PAPER_BALL, **FAST_SIM, **setting.sim, 'seed': options.seed}}


def _check_parameters(node: str, declared, overrides: dict) -> None:
    names = {param.name for param in declared}
    missing = sorted(set(overrides) - names)
    if missing:
        raise DemoSetupError(f'{node} has no parameter {", ".join(map(repr, missing))}, which the '
                             'demo needs; update the installed turtle_kick')


def _start(node: str, namespace: str, parameters: dict) -> NodeProcess:
    """Start the installed ``node`` with its shipped parameter file, then ``parameters``."""
    return start_node(node, namespace, [config_dir() / f'{node}.yaml'], parameters)


def _shoot_setting(name: str, options: Options, bar) -> tuple[list[list], list]:
    """
    All shots of one setting: a fresh pair of node processes in namespace /demo_<pid>_<name>.

    Returns the shots per target and all of them in firing order.
    """
    from turtle_kick.demo.client import DemoClient  # rclpy: after isolate_dds()
    from turtle_kick.nodes import topics
    namespace = f'/demo_{os.getpid()}_{name.replace("-", "_")}'
    parameters = node_parameters(name, options)
    processes = [_start(node, namespace, parameters[node])
                 for node in ('kick_planner', 'kicker_sim')]
    client = None
    bar.set_description(name)
    try:
        for process in processes:
            process.wait_ready()
        processes[1].wait_commanded()           # kicker_sim hears the planner's commands
        client = DemoClient(namespace, odometry=bool(SETTINGS[name].sim.get('drive')))
        client.connect()
        processes[1].wait_commanded(commands=(topics.TARGET,))   # its plate: our targets
        targets = TARGETS[options.bounces]
        records, order = [[] for _ in targets], []
        for i in range(options.shots * (1 if SETTINGS[name].in_turn else len(targets))):
            k = i % len(targets) if SETTINGS[name].in_turn else i // options.shots
            order.append(client.shoot(targets[k]))
            records[k].append(order[-1])
            bar.update(1)
    except RuntimeError as error:        # demo_client.NoAnswer, or a node that did not start
        raise DemoError(f'{name}: {error}\n' + '\n'.join(
            f'--- {p.log_path}\n{p.log()[-1500:]}' for p in processes)) from None
    finally:
        if client is not None:
            client.close()
        codes = {Path(p.command[0]).name: p.stop() for p in processes}
    if any(codes.values()):
        raise DemoError(f'{name}: the nodes exited with {codes} (0 expected); logs: '
                        + ', '.join(str(p.log_path) for p in processes))
    return records, order


def _impacts(shots) -> list:
    return [s.impact for s in shots if s.impact is not None]


def _on_the_arc(order: list, bounces: int, floor: float) -> list:
    """
    Return the shots, those that reach the plate on another arc than ``bounces`` as misses.

    A ball that meets the plate before its bounce (or after one bounce too many) is not the
    shot asked for: its impact does not count, and its reason says on which arc it came.
    """
    out = []
    for shot in order:
        if shot.impact is not None and shot.ball_path is not None:
            arc = bounces_before(shot.ball_path, shot.impact, floor)
            shot = replace(shot, arc=arc) if arc == bounces else replace(
                shot, arc=arc, impact=None,
                reason=f'the ball reached the plate after {arc} bounce(s), not {bounces}')
        out.append(shot)
    return out


def _stats(records, hit_radius: float) -> list[TargetStats]:
    return [target_stats(shots[0].target, len(shots), _impacts(shots), hit_radius)
            for shots in records]


def _miss(shot) -> float | None:
    return None if shot.impact is None else float(np.linalg.norm(shot.impact - shot.target))


def _table_records(name: str, order: list, targets) -> list[list]:
    """Return the shots per target that Table I counts: all, or an in-turn setting's last 50."""
    counted = order[-TABLE_LAST:] if SETTINGS[name].in_turn else order
    records = [[s for s in counted if s.target == tuple(float(v) for v in t)] for t in targets]
    return [shots for shots in records if shots]


def _setting_summary(name: str, records, stats: list[TargetStats], options: Options,
                     order: list) -> dict:
    misses = [float(np.linalg.norm(s.impact - s.target)) for shots in records for s in shots
              if s.impact is not None]
    shots = sum(len(s) for s in records)
    return {
        'description': SETTINGS[name].description,
        'parameters': node_parameters(name, options),
        'mean_miss_cm': 100 * float(np.mean(misses)) if misses else None,
        'max_miss_cm': 100 * float(np.max(misses)) if misses else None,
        'hit_rate': sum(s.hits for s in stats) / shots,
        'not_fired': [s.reason for shots_ in records for s in shots_ if not s.fired],
        'wrong_arc': [s.reason for shots_ in records for s in shots_
                      if s.arc is not None and s.arc != options.bounces],
        'shots': [{'target': list(s.target), 'fired': s.fired, 'miss': _miss(s), 'arc': s.arc}
                  for s in order],
        'targets': [{**st.to_dict(), 'duty_cycles': [s.duty_cycle for s in shots_],
                     'impact_points': [None if s.impact is None else s.impact.tolist()
                                       for s in shots_]}
                    for st, shots_ in zip(stats, records)],
    }


def _trajectory_plot(name: str, records, stats, ball: Ball, path: Path) -> Path | None:
    """Fig. 10 for the first shot at the target this setting missed worst."""
    worst = max(range(len(stats)), key=lambda i: np.nan_to_num(stats[i].mean_miss, nan=np.inf))
    shot = next((s for s in records[worst] if s.fired), None)
    if shot is None:
        return None
    floor = ball.radius + BOUNCE_FLOOR
    x, _, z = shot.target
    return plots.trajectory_figure(
        path, shot.predicted_path, shot.ball_path, sampled_bounces(shot.predicted_path, floor),
        sampled_bounces(shot.ball_path, floor),
        ('predicted by kick_planner (static map)', 'simulated by kicker_sim (interaction model)'),
        shot.target, title=f'{name}: shot at {x:g} m, {z:g} m high (Fig. 10 style)')


def run(options: Options) -> dict:
    """
    Run the experiment and return the summary.

    Writes the PNGs and summary.json to ``options.output_dir``.
    """
    started = time.monotonic()
    log_dir = isolate_dds()
    from turtle_kick.nodes import kick_planner, kicker_sim  # rclpy: after isolate_dds()
    declared = {'kick_planner': kick_planner.PARAMETERS, 'kicker_sim': kicker_sim.PARAMETERS}
    for name in options.settings:
        for node, overrides in node_parameters(name, options).items():
            _check_parameters(node, declared[node], overrides)
    output = Path(options.output_dir)
    output.mkdir(parents=True, exist_ok=True)
    ball = load_section(Ball, 'ball', 'ball.yaml')
    hit_radius = 2 * ball.radius
    targets = TARGETS[options.bounces]
    results, stats, written, curves = {}, {}, {}, {}
    total = sum(options.shots * (1 if SETTINGS[n].in_turn else len(targets))
                for n in options.settings)
    with tqdm(total=total, unit='shot', disable=None, leave=False) as bar:
        for name in options.settings:
            Path(node_parameters(name, options)['kick_planner'].get(
                'correction_file', output / '.none')).unlink(missing_ok=True)
            _, order = _shoot_setting(name, options, bar)
            order = _on_the_arc(order, options.bounces, ball.radius + BOUNCE_FLOOR)
            records = _table_records(name, order, targets)
            stats[name] = _stats(records, hit_radius)
            results[name] = _setting_summary(name, records, stats[name], options, order)
            if SETTINGS[name].in_turn:
                curves[name] = [_miss(s) for s in order]
            written[f'impacts_{name}'] = plots.impact_figure(
                output / f'impacts_{name}.png', targets,
                [_impacts(shots) for shots in records], hit_radius=hit_radius,
                title=f'{name}: {options.shots} shots per target (Fig. 12 style)')
            if name == options.settings[0]:
                trajectory = _trajectory_plot(name, records, stats[name], ball,
                                              output / 'trajectory.png')
                if trajectory is not None:
                    written['trajectory'] = trajectory
    if curves:
        written['learning_curve'] = learning_curve_figure(
            output / 'learning_curve.png', curves,
            title=f'miss over the shot number ({", ".join(curves)})')
    summary = {
        'experiment': {'targets': targets, 'bounces': options.bounces, 'shots': options.shots,
                       'seed': options.seed, 'hit_radius_m': hit_radius},
        'settings': results,
        'table': table(stats),
        'files': {key: str(path) for key, path in written.items()},
    }
    summary['files']['summary'] = str(output / 'summary.json')
    summary['seconds'] = time.monotonic() - started
    summary = to_jsonable(summary)
    (output / 'summary.json').write_text(json.dumps(summary, indent=1))
    if log_dir is not None:
        shutil.rmtree(log_dir, ignore_errors=True)
    return summary
