"""
What the air does to the map's paths: a per-map table of the height defect at a range.

The planner's loop in air (:mod:`turtle_kick.model.map.inversion`) solves the airless closed
form plus a correction c of the height error, and sets c from the air evaluation of one path.
A good first c saves air evaluations: :class:`AirDefects` tabulates, for the paths of a coarse
grid over the reduced map's inputs (duty cycle, lever angle), the defect
D = e_air - e_airless at ranges 0.5 m apart (both at the same range, so the target's height
cancels), built once per reduced map and arc count. It is interpolated bilinearly in the
inputs, for a fixed set of them at once (:meth:`AirDefects.at_inputs`: the planner's grid
start, once per grid), then with a cubic in the range (:func:`at_range`, per target): the grid
start in air is the grid path whose corrected error is smallest, and its defect the loop's
first c.
"""
from __future__ import annotations

import math

import numpy as np
from turtle_kick.model.air.path_point import air_range_point
from turtle_kick.model.ball import Ball
from turtle_kick.model.map.path_gradient import path_point

#: The coarse grid over (duty cycle, lever angle) and the ranges [m] of the table.
GRID = (9, 5)
RANGES = np.arange(1.5, 11.01, 0.5)
_FIRST_RANGE, _RANGE_STEP, _RANGE_COUNT = float(RANGES[0]), 0.5, len(RANGES)


class AirDefects:
    """D(u, r) = e_air - e_airless of the reduced map's path from input u at range r."""

    def __init__(self, reduced, ball: Ball):
        self.reduced, self.ball = reduced, ball
        self._duty = np.linspace(reduced.lower[0], reduced.upper[0], GRID[0]).tolist()
        self._lever = np.linspace(reduced.lower[1], reduced.upper[1], GRID[1]).tolist()
        self._tables = {}
        self._at_inputs = {}             # bounces -> (the inputs, their defects) asked last

    def _table(self, bounces: int):
        """Return the defects (duty, lever, range) as nested lists, nan where invalid."""
        table = self._tables.get(bounces)
        if table is None:
            table = [[[self._defect(duty, lever, r, bounces) for r in RANGES.tolist()]
                      for lever in self._lever] for duty in self._duty]
            self._tables[bounces] = table
        return table

    def _defect(self, duty, lever, r, bounces):
        q = self.reduced.point(duty, lever)[0].tolist()
        air = air_range_point(q, (r, 0.0, 0.0), bounces, self.ball)
        airless = path_point(q, (r, 0.0, 0.0), bounces, self.ball)
        return air.height_error - airless.height_error if air.valid and airless.valid \
            else math.nan

    def at_inputs(self, inputs, bounces: int) -> np.ndarray:
        """
        Return D at each of the table's ranges for fixed inputs (N, 2): (ranges, N).

        Bilinear in the inputs; a corner whose path ends before a range drops out there and
        the others share its weight (near the edge of the reachable the table extrapolates);
        nan where no corner has a value. A row per range: a target reads four rows. The
        answer for the inputs asked last is kept (a grid start made again after a learned
        correction asks for the same).
        """
        inputs = np.asarray(inputs, dtype=float).reshape(-1, 2)
        kept = self._at_inputs.get(bounces)
        if kept is not None and np.array_equal(kept[0], inputs):
            return kept[1]
        table = np.array(self._table(bounces))                   # (duty, lever, range)
        i, s = _cells(self._duty, inputs[:, 0])
        j, t = _cells(self._lever, inputs[:, 1])
        total = np.zeros((len(inputs), _RANGE_COUNT))
        weight = np.zeros_like(total)
        for di, a in ((0, 1 - s), (1, s)):
            for dj, b in ((0, 1 - t), (1, t)):
                values = table[i + di, j + dj]
                known = np.isfinite(values)
                share = (a * b)[:, None] * known
                total += share * np.where(known, values, 0.0)
                weight += share
        with np.errstate(invalid='ignore', divide='ignore'):
            defects = np.ascontiguousarray(np.where(weight > 0, total / weight, np.nan).T)
        defects.flags.writeable = False                          # shared by the grid starts
        self._at_inputs[bounces] = (inputs.copy(), defects)
        return defects


def at_range(defects, target_range: float) -> np.ndarray:
    """
    Return the defects (ranges, N) of :meth:`AirDefects.at_inputs` at one range: (N,).

    A cubic through the four ranges around it; linear between the two nearest where one of
    those four has no value.
    """
    position = (target_range - _FIRST_RANGE) / _RANGE_STEP
    m = min(max(int(position) - 1, 0), _RANGE_COUNT - 4)
    x = position - m                                     # in [0, 3]: nodes m .. m + 3
    weights = (-(x - 1) * (x - 2) * (x - 3) / 6, x * (x - 2) * (x - 3) / 2,
               -x * (x - 1) * (x - 3) / 2, x * (x - 1) * (x - 2) / 6)
    cubic = np.array(weights) @ defects[m:m + 4]
    low = min(max(int(position), 0), _RANGE_COUNT - 2)
    share = min(max(position - low, 0.0), 1.0)
    nearest = defects[low] if share == 0.0 else defects[low + 1] if share == 1.0 \
        else (1.0 - share) * defects[low] + share * defects[low + 1]
    return np.where(np.isfinite(cubic), cubic, nearest)


def _cells(nodes, values):
    """Return the cell indices i and the shares in [0, 1] of ``values`` between i and i + 1."""
    step = nodes[1] - nodes[0]
    i = np.clip(((values - nodes[0]) / step).astype(int), 0, len(nodes) - 2)
    return i, np.clip((values - np.asarray(nodes)[i]) / step, 0.0, 1.0)
