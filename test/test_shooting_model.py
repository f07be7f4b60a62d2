"""The shooting physics (model/shooting): goal-plane crossing, cylinder clearance, keeper reach."""
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from turtle_kick.files.config import load_section
from turtle_kick.model.air.trajectory import AirTrajectory
from turtle_kick.model.ball import Ball
from turtle_kick.model.shooting.goal import (
    first_crossing,
    GOAL,
    Goal,
    GoalPose,
    mouth_outcome,
    OVER,
    POST,
    SHORT,
    WIDE,
)
from turtle_kick.model.shooting.opponents import (
    _samples_at,
    clearance,
    cylinder_distance,
    Keeper,
    keeper_clearance,
    reach_distance,
    touches,
)
from turtle_kick.model.shooting.paths import sample_paths, sample_times

BALL = load_section(Ball, 'ball', 'ball.yaml')          # real air on turf
STEP = 0.02       # s: the shot chooser's sample spacing (ShootSettings.step)
GOAL_SIZE = Goal(2.0, 1.0, 0.125, 0.6)
R = BALL.radius


def random_kicks(rng, n):
    """Kicks from the robot towards a goal 5-7 m ahead: 6-12 m/s, 0-40 degrees, some spin."""
    speed, elevation = rng.uniform(6, 12, n), rng.uniform(0.0, 0.7, n)
    heading = rng.uniform(-0.15, 0.15, n)
    q0 = np.zeros((n, 9))
    q0[:, 0], q0[:, 2] = 0.3, R
    q0[:, 3] = speed * np.cos(elevation) * np.cos(heading)
    q0[:, 4] = speed * np.cos(elevation) * np.sin(heading)
    q0[:, 5] = speed * np.sin(elevation)
    q0[:, 6:9] = rng.normal(0, 10, (n, 3))
    return q0


def test_goal_plane_crossing_against_the_path_s_own_crossing_and_fine_sampling():
    """
    Linear between 20 ms samples vs AirTrajectory.plane_crossing (Newton) and 0.2 ms samples.

    Within 1 mm in flight; where the ball bounces within a sample of the line the segment cuts
    the bounce's corner, by up to |v_z| dt / 2 in height (on the floor, where the mouth has no
    margin to lose).
    """
    rng = np.random.default_rng(3)
    q0 = random_kicks(rng, 40)
    pose = GoalPose(6.0, 0.2, math.pi - 0.2)
    times = sample_times(2.5, STEP)
    states = sample_paths(q0, BALL, times)
    t, s, z, last, crossed = first_crossing(times, states[..., 0:3], pose)
    into_goal = [math.cos(0.2), -math.sin(0.2), 0.0]      # the plane's query: d rises through 0
    exact_t, exact = AirTrajectory(q0, BALL).plane_crossing([6.0, 0.2, 0.0], into_goal)
    ok = np.isfinite(exact_t) & (exact_t < 2.5)
    assert ok.sum() > 30 and np.array_equal(crossed, ok)
    d, exact_s = pose.to_goal(exact[ok])
    assert np.allclose(d, 0.0, atol=1e-6)
    flying = exact[ok, 2] > R + 0.05
    assert flying.sum() > 15
    assert np.allclose(t[ok][flying], exact_t[ok][flying], atol=2e-4)
    assert np.allclose(s[ok][flying], exact_s[flying], atol=1e-3)
    assert np.allclose(z[ok][flying], exact[ok, 2][flying], atol=1e-3)
    rows = np.flatnonzero(ok)
    vz = np.maximum(np.abs(states[rows, last[ok], 5]), np.abs(states[rows, last[ok] + 1, 5]))
    corner = 0.5 * vz * STEP + 1e-3
    assert np.all(np.abs(z[ok] - exact[ok, 2]) <= corner)
    assert np.allclose(s[ok], exact_s, atol=5e-3)
    fine = sample_times(2.5, 2e-4)
    _, s_fine, z_fine, _, _ = first_crossing(fine, sample_paths(q0, BALL, fine)[..., 0:3], pose)
    assert np.allclose(z_fine[ok], exact[ok, 2], atol=1e-3)
    assert np.allclose(s_fine[ok], exact_s, atol=1e-3)


@pytest.mark.parametrize('s, z, crossed, outcome', [
    (0.0, R, True, GOAL),                      # rolling in along the floor: no floor margin
    (1.0 - R, 1.0 - R, True, GOAL),            # the corner, touching neither post nor bar
    (1.0 - R + 1e-3, 0.5, True, POST),
    (1.0 + 0.125 + R - 1e-3, 0.5, True, POST),
    (1.0 + 0.125 + R, 0.5, True, WIDE),
    (-2.0, 0.5, True, WIDE),
    (0.0, 1.0 - R + 1e-3, True, POST),          # the bar
    (0.0, 1.0 + 0.125 + R, True, OVER),
    (0.0, R, False, SHORT),
])
def test_mouth_outcome(s, z, crossed, outcome):
    assert mouth_outcome(np.array(s), np.array(z), np.array(crossed), GOAL_SIZE, R) == outcome


def test_goal_coordinates_round_trip():
    pose = GoalPose(5.0, -1.0, 2.5)
    points = pose.to_base([0.3, -0.7], [0.2, 0.9])
    d, s = pose.to_goal(points)
    assert np.allclose(d, 0.0) and np.allclose(s, [0.3, -0.7])


def test_cylinder_clearance_against_fine_sampling():
    """
    Segments of 20 ms samples vs the exact distance of every 0.1 ms sample, near a robot.

    Within 5 mm: the chord cuts the corner of a bounce between two samples (2 mm at 10 ms).
    """
    rng = np.random.default_rng(5)
    q0 = random_kicks(rng, 60)
    coarse, fine = sample_times(1.2, STEP), sample_times(1.2, 1e-4)
    paths_coarse = sample_paths(q0, BALL, coarse)[..., 0:3]
    paths_fine = sample_paths(q0, BALL, fine)[..., 0:3]
    centre, radius, height = (3.0, 0.1), 0.26, 0.8
    last = np.full(60, coarse.size)
    gap = clearance(coarse, paths_coarse, last, centre, radius, height, R, within=np.inf)
    truth = np.min(cylinder_distance(paths_fine, centre, radius, height), axis=-1) - R
    assert np.any(truth < 0) and np.any(truth > 0)
    assert np.allclose(gap, truth, atol=5e-3)
    clear = np.abs(truth) > 5e-3
    assert np.array_equal((gap < 0)[clear], (truth < 0)[clear])
    # Gaps beyond ``within`` may read inf; those within it are measured all the same.
    culled = clearance(coarse, paths_coarse, last, centre, radius, height, R, within=0.1)
    assert np.array_equal(culled[gap <= 0.1], gap[gap <= 0.1]) and np.all(culled[gap > 0.1] > 0.1)


@pytest.mark.parametrize('grow', [None, lambda t: reach_distance(t, KEEPER)])
def test_touches_is_a_negative_clearance(grow):
    """The chance's test (touches, ends first) == clearance < 0, batched as the chooser does."""
    rng = np.random.default_rng(8)
    q0 = random_kicks(rng, 240)
    times = sample_times(1.2, STEP)
    paths = sample_paths(q0, BALL, times)[..., 0:3].reshape(3, 80, times.size, 3)
    last = rng.integers(-1, times.size - 1, (3, 80))
    for centre in ((3.0, 0.1), (5.0, -0.3), (1.0, 0.0)):
        gap = clearance(times, paths, last, centre, 0.3, 0.8, R, grow)
        hit = touches(times, paths, last, centre, 0.3, 0.8, R, grow)
        assert np.any(hit) and np.any(~hit) and np.array_equal(hit, gap < 0)
    assert np.array_equal(touches(times, paths[0, 0], last[0, 0], (3.0, 0.1), 0.3, 0.8, R),
                          clearance(times, paths[0, 0], last[0, 0], (3.0, 0.1), 0.3, 0.8, R) < 0)


def test_cylinder_distance_is_the_distance_to_the_solid():
    centre, radius, height = (1.0, 2.0), 0.3, 0.8
    points = np.array([[1.0, 2.0, 0.5],       # inside
                       [2.0, 2.0, 0.5],       # beside: 1.0 - 0.3
                       [1.0, 2.0, 1.3],       # above: 1.3 - 0.8
                       [1.0 + 0.3 + 0.3, 2.0 + 0.0, 0.8 + 0.4]])   # off the rim: hypot(0.3, 0.4)
    assert np.allclose(cylinder_distance(points, centre, radius, height), [0.0, 0.7, 0.5, 0.5])


KEEPER = Keeper(body_radius=0.2, body_height=0.8, frame_extension=0.1, reaction_time=0.2,
                top_speed=2.0, acceleration=4.0)


def test_keeper_reach_by_hand():
    """Reaction 0.2 s, 4 m/s^2, 2 m/s: top speed after 0.5 s of motion, at 0.5 m."""
    # 0.1 s: still reacting; 0.5 s: 0.3 s accelerating, 4 * 0.3^2 / 2 = 0.18 m;
    # 1.0 s: 0.5 s to top speed (0.5 m) and 0.3 s at 2 m/s (0.6 m) = 1.1 m.
    assert reach_distance([0.1, 0.5, 0.7, 1.0], KEEPER) == pytest.approx([0.0, 0.18, 0.5, 1.1])


def test_keeper_clearance_by_hand():
    """A ball held still beside and above the keeper: the gap is distance - reach - R."""
    times = np.linspace(0.0, 0.5, 51)
    beside = np.tile([0.5, 0.0, 0.3], (51, 1))            # 0.5 m from the keeper at the origin
    above = np.tile([0.0, 0.0, 1.2], (51, 1))              # over its head
    gaps = keeper_clearance(times, np.stack([beside, above]), np.array([49, 49]), (0.0, 0.0),
                            KEEPER, 0.1, within=1.0)
    # beside: 0.5 - (0.2 body + 0.1 frame + 0.18 reach at 0.5 s) - 0.1 = -0.08: it gets there
    # above: 1.2 - (0.8 + 0.1 raised frame) - 0.1 = 0.2, whatever it reaches sideways
    assert gaps == pytest.approx([-0.08, 0.2])
    # Until 0.1 s it is still reacting: 0.5 - 0.3 - 0.1 = 0.1 clear (beyond its reach: inf).
    early = keeper_clearance(times, beside[None], np.array([9]), (0.0, 0.0), KEEPER, 0.1)
    assert early > 0.1 - 1e-12


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 5), st.integers(1, 4), st.integers(2, 9), st.integers(0, 12),
       st.sampled_from(['contiguous', 'a slice of states', 'transposed']), st.integers(0, 99))
def test_the_record_gather_is_numpy_fancy_indexing(b, n, m, k, layout, seed):
    """``_samples_at`` (points as 24-byte records) is ``points[batch, :, sample]``, any layout."""
    rng = np.random.default_rng(seed)
    points = {'contiguous': lambda: rng.normal(size=(b, n, m, 3)),
              'a slice of states': lambda: rng.normal(size=(b, n, m, 9))[..., 3:6],
              'transposed': lambda: np.swapaxes(rng.normal(size=(b, m, n, 3)), 1, 2)}[layout]()
    batch, sample = rng.integers(0, b, k), rng.integers(0, m, k)
    assert np.array_equal(_samples_at(points, batch, sample), points[batch, :, sample])
