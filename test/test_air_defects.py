"""
The air's defect table and the grid start in air it sets: what the planner's air loop starts from.

The table's values against the paths flown again (air and airless at each corner, independent of
the table), its range interpolation against a cubic it must reproduce, and the start it gives
far targets (where the airless start's path ends short in air) against the air model's own
paths.
"""
import functools
import math

import numpy as np
import pytest
from turtle_kick.app.planner import Planner
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.air.path_point import air_range_point
from turtle_kick.model.map import inversion
from turtle_kick.model.map.air_defects import AirDefects, at_range, GRID, RANGES
from turtle_kick.model.map.path_gradient import path_point
from turtle_kick.model.robot.handling import potentiometers_from_offset

OFFSET = (0.01, 0.0)
#: Reachable targets 8.25-9.3 m away: the airless grid start's path, with the last target's
#: correction, ended short of them in air (the planner then flew its 13 x 9 air grid).
FAR_TARGETS = [(8.25, -2.54, 0.92), (9.0, 0.0, 0.6), (8.77, 0.74, 1.21), (9.3, 0.0, 1.2)]


@pytest.fixture(scope='module')
def in_air():
    """Load the shipped map with the shipped ball (air on turf); its reduced map's defects."""
    static_map, robot = load_checked_map()
    reduced = static_map.reduce(*OFFSET, robot.solenoid.nominal_voltage)
    return static_map, robot, reduced, AirDefects(reduced, robot.ball)


def _flown_defect(reduced, ball, duty, lever, target_range):
    """Return D = e_air - e_airless of the path from (duty, lever) at a range, flown again."""
    q = reduced.point(duty, lever)[0].tolist()
    air = air_range_point(q, (target_range, 0.0, 0.0), 0, ball)
    airless = path_point(q, (target_range, 0.0, 0.0), 0, ball)
    return air.height_error - airless.height_error if air.valid and airless.valid else math.nan


def test_the_table_at_fixed_inputs_is_bilinear_in_its_corners_flown_paths(in_air):
    """
    At the table's ranges: the bilinear blend of the four corners' defects, flown again.

    A corner whose path ends short drops out and the others share its weight; nan where all
    four do.
    """
    _, robot, reduced, defects = in_air
    rng = np.random.default_rng(7)
    inputs = rng.uniform(reduced.lower, reduced.upper, (25, 2))
    found = defects.at_inputs(inputs, 0).T
    duty = np.linspace(reduced.lower[0], reduced.upper[0], GRID[0])
    lever = np.linspace(reduced.lower[1], reduced.upper[1], GRID[1])
    checked = dropped = 0
    for (u_duty, u_lever), row in zip(inputs, found):
        i = min(int((u_duty - duty[0]) / (duty[1] - duty[0])), GRID[0] - 2)
        j = min(int((u_lever - lever[0]) / (lever[1] - lever[0])), GRID[1] - 2)
        s = (u_duty - duty[i]) / (duty[1] - duty[0])
        t = (u_lever - lever[j]) / (lever[1] - lever[0])
        for k in range(0, len(RANGES), 3):
            corners = [(_flown_defect(reduced, robot.ball, duty[i + a], lever[j + b], RANGES[k]),
                        (s if a else 1 - s) * (t if b else 1 - t))
                       for a in (0, 1) for b in (0, 1)]
            known = [(d, w) for d, w in corners if math.isfinite(d)]
            dropped += len(known) < 4
            if not known:
                assert math.isnan(row[k])
                continue
            expected = sum(d * w for d, w in known) / sum(w for _, w in known)
            assert row[k] == pytest.approx(expected, abs=1e-12)
            checked += 1
    assert checked > 50 and dropped > 0


def test_the_range_interpolation_reproduces_a_cubic_and_falls_back_to_linear():
    """A cubic in the range is interpolated exactly; with a node missing, linearly."""
    rng = np.random.default_rng(3)
    coefficients = rng.normal(0.0, 1.0, (5, 4))
    values = np.polynomial.polynomial.polyval(RANGES, coefficients.T).T   # (ranges, 5)
    for target_range in np.linspace(RANGES[0], RANGES[-1], 37):
        expected = np.polynomial.polynomial.polyval(target_range, coefficients.T)
        np.testing.assert_allclose(at_range(values, target_range), expected, rtol=1e-9,
                                   atol=1e-9)
    holed = values.copy()
    holed[10] = np.nan                                     # 6.5 m
    between = 0.7 * values[11] + 0.3 * values[12]          # 7.15 m: between 7 and 7.5 m
    np.testing.assert_allclose(at_range(holed, 7.15), between, rtol=1e-12)
    assert np.all(np.isnan(at_range(holed, RANGES[10])))


@pytest.mark.parametrize('target', FAR_TARGETS)
def test_far_targets_start_on_a_path_that_reaches_them_in_air(in_air, target, monkeypatch):
    """
    The grid start in air is a path that reaches the range: no fallback grid of air paths.

    Planned right after a target at 5 m (whose correction the air loop keeps), each far
    target hits within the air loop's 0.5 mm without the fallback's grid restart
    (:meth:`AirLayer.grid_start`), which the airless start needed for the first two.
    """
    static_map, robot, _, _ = in_air
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, OFFSET)
    planner.set_potentiometers(float(volts[0]), float(volts[1]), 0.0)
    planner.set_capacitor_voltage(400.0, 0.0)
    assert planner.plan((5.0, 0.1, 1.0), 0, 0.0).reachable

    def no_grid(*_):
        raise AssertionError('the fallback flew its grid of air paths')

    monkeypatch.setattr(inversion.AirLayer, 'grid_start', no_grid)
    plan = planner.plan(target, 0, 0.0)
    assert plan.reachable, plan.reason
    assert plan.predicted_miss < 5e-4


def test_a_shortest_step_in_air_is_judged_by_its_miss(in_air):
    """
    Newton on the air model's paths, where its two conditions are nearly parallel, hits.

    Its step then zeroes the height error alone (the shortest step); judged by the whole
    residual, the v_z0 condition that the air shot cannot meet turned that step down and
    Newton stopped 1.1 mm short. From the air grid's start for a far target, it now hits
    within the inner loop's 0.2 mm.
    """
    static_map, robot, _, _ = in_air
    planner = Planner(static_map, robot)
    volts = potentiometers_from_offset(robot.handler, robot.ball.radius, OFFSET)
    planner.set_potentiometers(float(volts[0]), float(volts[1]), 0.0)
    planner.set_capacitor_voltage(400.0, 0.0)
    target = FAR_TARGETS[0]
    assert planner.plan(target, 0, 0.0).reachable
    inverter = planner._inverter(*planner.measured_state()[:2])
    air, box = inverter._air, inverter._first_step_box
    want_z = float(inverter.desired_state(target, 0).ball_state[5])
    start = air.grid_start(target, 0, inverter._first_step_bounds, want_z, False)
    points = functools.partial(air.point, inputs=(0, 1))
    u = inverter._direct_solve(points, start, target, 0, want_z, box)
    assert abs(points(tuple(u.tolist()), target, 0).error) < 2e-4
