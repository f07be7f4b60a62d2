"""
Figures in the style of the paper, written as PNG files (matplotlib's Agg renderer).

Each function takes numpy data and an output path and draws one figure of a fixed size at
:data:`DPI`, so every PNG of a kind has the same pixel size (width x height,
:func:`pixel_size`):

- ``impacts``, :func:`impact_figure` (Fig. 12): 1200 x 500
- ``trajectory``, :func:`trajectory_figure` (Fig. 10): 800 x 600
- ``map``, :func:`map_figure` (Fig. 9): 800 x 600
- ``shot``, :func:`shot_figure` (the goal seen from the ball): 800 x 500
- ``reliability``, :func:`reliability_figure` (predicted chance against scored): 600 x 600

No pyplot: figures are plain :class:`matplotlib.figure.Figure` objects on an Agg canvas, so
nothing depends on (or changes) the process's matplotlib backend.
"""
from __future__ import annotations

from itertools import cycle
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Ellipse
import numpy as np
from turtle_kick.analysis.shot_analysis import distance_to_path, plate_coordinates

DPI = 100
SIZES = {'impacts': (12.0, 5.0), 'trajectory': (8.0, 6.0), 'map': (8.0, 6.0),
         'shot': (8.0, 5.0), 'reliability': (6.0, 6.0)}   # inches
COLOURS = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown')


def pixel_size(kind: str) -> tuple[int, int]:
    """(width, height) in pixels of every PNG of ``kind`` (a key of :data:`SIZES`)."""
    width, height = SIZES[kind]
    return round(width * DPI), round(height * DPI)


def _figure(kind: str) -> Figure:
    figure = Figure(figsize=SIZES[kind], dpi=DPI, layout='constrained')
    FigureCanvasAgg(figure)
    return figure


def _save(figure: Figure, path) -> Path:
    path = Path(path)
    figure.savefig(path, dpi=DPI, format='png')
    return path


def _ellipse(mean, covariance, colour) -> Ellipse:
    """Return the one-standard-deviation ellipse of a 2-D Gaussian (the paper's ref. [17])."""
    variances, axes = np.linalg.eigh(covariance)
    major = axes[:, 1]
    width, height = 2.0 * np.sqrt(np.maximum(variances[::-1], 0.0))
    return Ellipse(mean, width, height, angle=np.degrees(np.arctan2(major[1], major[0])),
                   fill=False, edgecolor=colour, linewidth=1.5)


def impact_figure(path, targets, impacts, hit_radius: float | None = None,
                  title: str = '') -> Path:
    """
    Fig. 12/13: impacts on the plate, one panel per target distance.

    ``targets`` (T, 3) in base_link; ``impacts`` a list of T arrays (K_t, 3) where the ball
    crossed each target's plate. Per target: the target cross, the impacts (+),
    their mean (star), the one-standard-deviation ellipse and, with ``hit_radius``, the circle
    within which a shot counts as a hit. x is sideways (right of the robot), z the height.
    """
    targets = np.asarray(targets, dtype=float).reshape(-1, 3)
    impacts = [np.asarray(i, dtype=float).reshape(-1, 3) for i in impacts]
    if len(impacts) != len(targets):
        raise ValueError('one array of impacts per target')
    distances = np.round(np.hypot(targets[:, 0], targets[:, 1]), 3)
    panels = np.unique(distances)
    figure = _figure('impacts')
    axes = figure.subplots(1, len(panels), sharex=True, sharey=True, squeeze=False)[0]
    plate = [plate_coordinates(i, t) for i, t in zip(impacts, targets)]
    spread = max([0.5] + [float(np.abs(p[:, 0]).max()) + 0.05 for p in plate if len(p)])
    top = max([float(z) + (hit_radius or 0.0) for z in targets[:, 2]]
              + [float(p[:, 1].max()) for p in plate if len(p)]) + 0.1
    for ax, distance in zip(axes, panels):
        for colour, index in zip(cycle(COLOURS), np.flatnonzero(distances == distance)):
            target = plate_coordinates(targets[index], targets[index])
            points = plate[index]
            if hit_radius:
                ax.add_patch(Circle(target, hit_radius, fill=False, linestyle=':', color='0.6'))
            ax.plot(points[:, 0], points[:, 1], '+', color=colour, markersize=7, zorder=3)
            if len(points):
                mean = points.mean(axis=0)
                ax.plot(*mean, '*', color=colour, markersize=12, markeredgecolor='k', zorder=4)
                if len(points) > 1:
                    ax.add_patch(_ellipse(mean, np.cov(points.T), colour))
            ax.plot(*target, 'x', color='k', markersize=10, markeredgewidth=2, zorder=1)
        ax.set_title(f'{distance:g} m to the plate')
        ax.set_xlabel('x, sideways [m]')
        ax.grid(alpha=0.3)
        ax.set_aspect('equal', adjustable='box')     # the hit circle stays a circle
    axes[0].set_xlim(-spread, spread)
    axes[0].set_ylim(0.0, top)
    axes[0].set_ylabel('z, height [m]')
    handles = [Line2D([], [], color='k', marker='x', ls='', markeredgewidth=2, label='target'),
               Line2D([], [], color='0.3', marker='+', ls='', label='impact'),
               Line2D([], [], color='0.3', marker='*', ls='', markersize=10, label='mean impact'),
               Line2D([], [], color='0.3', label='one standard deviation')]
    if hit_radius:
        handles.append(Line2D([], [], color='0.6', ls=':',
                              label=f'hit: within {hit_radius:.3g} m'))
    figure.legend(handles=handles, loc='outside lower center', ncols=len(handles), frameon=False)
    if title:
        figure.suptitle(title)
    return _save(figure, path)


def trajectory_figure(path, predicted, actual=None, predicted_bounces=None, actual_bounces=None,
                      labels=('predicted', 'simulated'), target=None, title: str = '',
                      airless=None) -> Path:
    """
    Plot Fig. 10: the side view of a predicted path and, optionally, the actual one.

    The side view shows the horizontal distance from the robot centre, the base_link origin,
    vs height of a predicted path (N, 3) and, optionally, the actual one (M, 3) with, below,
    the absolute error: each actual position's smallest distance to the predicted path. Bounce
    points (B, 3) and a ``target`` (3,) are marked; ``airless`` (K, 3), dashed, is the
    predicted kick flown without air.
    """
    def side(points):
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.hypot(points[:, 0], points[:, 1]), points[:, 2]

    predicted = np.asarray(predicted, dtype=float).reshape(-1, 3)
    figure = _figure('trajectory')
    paths = [(predicted, predicted_bounces, labels[0], 'tab:blue', 'o')]
    if actual is not None:
        actual = np.asarray(actual, dtype=float).reshape(-1, 3)
        paths.append((actual, actual_bounces, labels[1], 'tab:orange', 's'))
        top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    else:
        top, bottom = figure.subplots(1, 1), None
    bounce_label = 'bounces'
    for points, bounces, label, colour, marker in paths:
        top.plot(*side(points), '-', marker=marker, markevery=max(1, len(points) // 25),
                 markersize=4, color=colour, label=label)
        if bounces is not None and len(np.atleast_2d(bounces)):
            top.plot(*side(bounces), 'v', color=colour, markersize=9, markeredgecolor='k',
                     label=bounce_label)
            bounce_label = '_bounces'
    if airless is not None:
        top.plot(*side(airless), '--', color='tab:gray', label='same kick without air')
    if target is not None:
        top.plot(*side(target), 'x', color='k', markersize=10, markeredgewidth=2, label='target')
    top.set_ylabel('height of the ball centre [m]')
    top.set_ylim(bottom=0.0)
    top.grid(alpha=0.3)
    top.legend(loc='best')
    if bottom is not None:
        bottom.plot(side(actual)[0], 100.0 * distance_to_path(actual, predicted), color='k')
        bottom.set_ylabel('absolute error [cm]')
        bottom.set_ylim(bottom=0.0)
        bottom.grid(alpha=0.3)
    (bottom or top).set_xlabel('horizontal distance from the robot centre [m]')
    if title:
        figure.suptitle(title)
    return _save(figure, path)


def map_figure(path, duty_cycles, lever_angles, values, value_label: str, points=None,
               title: str = '') -> Path:
    """
    Plot Fig. 9: one initial-state component as a surface over duty cycle and lever angle.

    The duty cycle is (n,), the lever angle (m,), ``values`` (n, m); ``points`` (K, 3) of
    (duty cycle, lever angle, value), e.g. the interaction model's shots, are drawn as dots.
    """
    duty, lever = np.meshgrid(duty_cycles, lever_angles, indexing='ij')
    values = np.asarray(values, dtype=float)
    if values.shape != duty.shape:
        raise ValueError(f'values must have shape {duty.shape}, got {values.shape}')
    figure = _figure('map')
    ax = figure.add_subplot(projection='3d')
    surface = ax.plot_surface(duty, lever, values, cmap='viridis', alpha=0.85, linewidth=0)
    figure.colorbar(surface, ax=ax, shrink=0.6, label=value_label)
    ax.view_init(elev=25, azim=-130)
    if points is not None and len(points):
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        ax.scatter(points[:, 0], points[:, 1], points[:, 2], color='tab:red', s=12,
                   depthshade=False, label='interaction model')
        ax.legend(loc='upper left')
    ax.set_xlabel('duty cycle u1 [-]')
    ax.set_ylabel('lever angle u2 [rad]')
    ax.set_zlabel(value_label)
    if title:
        ax.set_title(title)
    return _save(figure, path)


def shot_figure(path, goal, ball_radius: float, crossings, scored, chosen, blockers=(),
                title: str = '') -> Path:
    """
    Draw the goal seen from the ball (along the goal's normal): mouth, frame, blockers, draws.

    ``crossings`` (N, 2): the draws' (s, z) on the goal plane (NaN where one does not cross),
    ``scored`` (N,) bool; ``chosen`` (s, z); ``blockers``: (label, s_low, s_high, top) boxes,
    e.g. the keeper's reach volume at the ball's arrival and the other robots.
    """
    from matplotlib.patches import Rectangle
    figure = _figure('shot')
    axes = figure.add_subplot()
    half, height, post = goal.inner_width / 2, goal.inner_height, goal.post_thickness
    axes.add_patch(Rectangle((-half - post, 0.0), goal.inner_width + 2 * post, height + post,
                             color='0.6', zorder=0))
    axes.add_patch(Rectangle((-half, 0.0), goal.inner_width, height, color='white', zorder=1))
    axes.add_patch(Rectangle((-half + ball_radius, ball_radius),
                             goal.inner_width - 2 * ball_radius, height - 2 * ball_radius,
                             fill=False, linestyle='--', edgecolor='0.4', zorder=2,
                             label='ball centre scores inside (a ball radius off the frame)'))
    for (label, low, high, top), colour in zip(blockers, cycle(COLOURS[1:])):
        axes.add_patch(Rectangle((low, 0.0), high - low, top, alpha=0.3, color=colour,
                                 zorder=3, label=label))
    crossings = np.asarray(crossings, dtype=float).reshape(-1, 2)
    scored = np.asarray(scored, dtype=bool)
    for mask, colour, label in ((scored, 'tab:green', 'draws: goal'),
                                (~scored, 'tab:red', 'draws: no goal')):
        if mask.any():
            axes.scatter(crossings[mask, 0], crossings[mask, 1], s=6, color=colour, zorder=4,
                         label=label)
    axes.plot([chosen[0]], [chosen[1]], marker='x', color='black', markersize=12, mew=2,
              zorder=5, linestyle='none', label='chosen target')
    axes.set_xlim(-half - 1.0, half + 1.0)
    axes.set_ylim(0.0, height + 0.8)
    axes.set_aspect('equal')
    axes.set_xlabel("along the goal line s [m] (+ to the shooter's right)")
    axes.set_ylabel('height z [m]')
    axes.set_title(title)
    axes.legend(loc='upper right', fontsize=7)
    return _save(figure, path)


def reliability_figure(path, predicted, scored, bins: int = 5, title: str = '') -> Path:
    """
    Draw predicted chances against what happened: the observed rate per bin of the chance.

    ``predicted`` (N,) chances in [0, 1], ``scored`` (N,) bool. Each bin's dot sits at its
    mean predicted chance and its observed rate, with the binomial standard error and its
    count; an honest prediction lies on the diagonal.
    """
    predicted = np.asarray(predicted, dtype=float)
    scored = np.asarray(scored, dtype=float)
    index = np.clip((predicted * bins).astype(int), 0, bins - 1)
    figure = _figure('reliability')
    axes = figure.add_subplot()
    axes.plot([0.0, 1.0], [0.0, 1.0], color='0.6', linestyle='--', label='honest')
    for b in range(bins):
        inside = index == b
        n = int(inside.sum())
        if not n:
            continue
        mean, rate = predicted[inside].mean(), scored[inside].mean()
        error = np.sqrt(max(rate * (1.0 - rate), 0.25 / n) / n)
        axes.errorbar([mean], [rate], yerr=[error], marker='o', color=COLOURS[0], capsize=3,
                      label='observed rate per bin (1 s.e.)' if b == index.min() else None)
        axes.annotate(f'n {n}', (mean, rate), textcoords='offset points', xytext=(6, -12),
                      fontsize=8)
    axes.set_xlim(0.0, 1.0)
    axes.set_ylim(0.0, 1.0)
    axes.set_aspect('equal')
    axes.set_xlabel('predicted chance of a goal')
    axes.set_ylabel('observed goal rate')
    axes.set_title(title, fontsize=9)
    axes.legend(loc='upper left', fontsize=8)
    return _save(figure, path)
