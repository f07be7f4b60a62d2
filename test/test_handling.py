"""Ball handler (section III-A, eq. 18, appendix B): geometry, calibration, errors."""
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from turtle_kick.model.robot import handling, InputBox
from turtle_kick.model.robot.handling import BallHandler, HandlerError

HANDLER = BallHandler()
RADIUS = 0.1155
BOX = InputBox()


def offsets_grid(n=7):
    x = np.linspace(*BOX.ball_offset_x, n)
    y = np.linspace(*BOX.ball_offset_y, n)
    return np.stack(np.meshgrid(x, y, indexing='ij'), axis=-1).reshape(-1, 2)


def test_nominal_ball_is_centred_in_front_on_the_floor():
    centre = handling.nominal_ball_position(HANDLER, RADIUS)
    assert centre[1] == pytest.approx(0.0, abs=1e-12)
    assert centre[2] == RADIUS
    assert 0.25 < centre[0] < 0.35


def test_ball_touches_both_wheels_and_the_floor():
    """Eq. (18) as corrected: |r_b - r_w|^2 = (R_b + R_w)^2 for both wheels, r_b,z = R_b."""
    offsets = offsets_grid()
    volts = handling.potentiometers_from_offset(HANDLER, RADIUS, offsets)
    centre, angles = handling.ball_from_potentiometers(HANDLER, RADIUS, *volts)
    for lever, angle in enumerate(angles):
        wheel = handling.wheel_centre(HANDLER, lever, angle)
        np.testing.assert_allclose(np.sum((centre - wheel) ** 2, axis=-1),
                                   (RADIUS + HANDLER.wheel_radius) ** 2, rtol=1e-12)
    np.testing.assert_array_equal(centre[:, 2], RADIUS)


def test_forward_then_inverse_returns_the_offset_over_the_lever_range():
    offsets = offsets_grid(11)
    volts = handling.potentiometers_from_offset(HANDLER, RADIUS, offsets)
    centre, angles = handling.ball_from_potentiometers(HANDLER, RADIUS, *volts)
    nominal = handling.nominal_ball_position(HANDLER, RADIUS)[:2]
    assert np.max(np.abs(centre[:, :2] - nominal - offsets)) < 1e-4  # 0.1 mm
    # The box really moves the levers over a good part of their range, both up and down.
    spread = np.ptp(np.concatenate(angles))
    assert spread > 0.2


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.45, 0.25), st.floats(-0.45, 0.25))
def test_inverse_then_forward_returns_the_lever_angles(left, right):
    """Any pair of angles that describes a ball comes back from that ball's position."""
    try:
        centre = handling.ball_position(HANDLER, RADIUS, left, right)
    except HandlerError:
        return
    for lever, angle in enumerate((left, right)):
        assert float(handling.lever_angle(HANDLER, RADIUS, lever, centre[:2])) == pytest.approx(
            angle, abs=1e-9)


def test_mirrored_ball_swaps_the_levers():
    left, right = handling.potentiometers_from_offset(HANDLER, RADIUS, (0.01, 0.015))
    angles = handling.angles_from_volts(HANDLER, left, right)
    mirrored = handling.angles_from_volts(
        HANDLER, *handling.potentiometers_from_offset(HANDLER, RADIUS, (0.01, -0.015)))
    assert float(mirrored[0]) == pytest.approx(float(angles[1]), abs=1e-12)
    assert float(mirrored[1]) == pytest.approx(float(angles[0]), abs=1e-12)
    # The ball moved to the left (+y): the left wheel rides higher than the right one.
    assert angles[0] > angles[1]


def test_calibration_fit_recovers_gain_and_offset():
    rng = np.random.default_rng(0)
    volts = np.linspace(0.8, 3.1, 6)
    angles = 0.26 * volts - 0.6 + rng.normal(0, 1e-4, volts.size)
    gain, offset = handling.fit_calibration(volts, angles)
    assert gain == pytest.approx(0.26, abs=2e-4) and offset == pytest.approx(-0.6, abs=5e-4)
    assert handling.fit_calibration([1.0, 3.0], [0.1, 0.5]) == pytest.approx((0.2, -0.1))


@pytest.mark.parametrize('volts, angles', [([1.0], [0.1]), ([2.0, 2.0], [0.1, 0.2]),
                                           ([1.0, 2.0], [0.1]), ([1.0, np.nan], [0.1, 0.2])])
def test_calibration_needs_two_distinct_finite_points(volts, angles):
    with pytest.raises(ValueError):
        handling.fit_calibration(volts, angles)


def test_volts_outside_the_calibrated_range_are_refused():
    low, high = HANDLER.volt_range(0)
    _, right = handling.potentiometers_from_offset(HANDLER, RADIUS, (0.0, 0.0))
    with pytest.raises(HandlerError, match='left potentiometer .* outside its calibrated range'):
        handling.ball_from_potentiometers(HANDLER, RADIUS, high + 0.5, right)
    with pytest.raises(ValueError, match='outside its calibrated range'):
        handling.ball_from_potentiometers(HANDLER, RADIUS, low - 0.5, right)


def test_a_lever_hanging_at_its_lowest_position_means_no_ball():
    left, right = handling.volts_from_angles(HANDLER, HANDLER.angle_range[0] + 0.01, 0.0)
    with pytest.raises(HandlerError, match='no ball: the left lever'):
        handling.ball_from_potentiometers(HANDLER, RADIUS, left, right)


def test_levers_that_describe_no_single_ball_are_refused():
    # One lever low and the other fairly high put the two wheel spheres too far apart ...
    with pytest.raises(HandlerError, match='wheel spheres do not meet'):
        handling.ball_position(HANDLER, RADIUS, -0.39, 0.11)
    # ... and a lever raised higher still leaves its wheel above any ball on the floor.
    with pytest.raises(HandlerError, match='right wheel is too high'):
        handling.ball_position(HANDLER, RADIUS, -0.39, 0.2)
    with pytest.raises(HandlerError, match='cannot reach'):
        handling.lever_angle(HANDLER, RADIUS, 0, (0.6, 0.0))


@settings(max_examples=300, deadline=None)
@given(left=st.floats(-1.0, 6.0), right=st.floats(-1.0, 6.0))
def test_one_reading_in_floats_is_the_batch_code(left, right):
    """The planner's single-reading conversion answers (and refuses) as the batch code."""
    try:
        centre, _ = handling.ball_from_potentiometers(HANDLER, RADIUS, left, right)
    except HandlerError as error:
        with pytest.raises(HandlerError) as caught:
            handling.ball_from_potentiometers_one(HANDLER, RADIUS, left, right)
        assert str(caught.value) == str(error)
        return
    one = handling.ball_from_potentiometers_one(HANDLER, RADIUS, left, right)
    np.testing.assert_allclose(one, centre, rtol=0, atol=1e-12)
