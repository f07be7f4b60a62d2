"""
The air's force law (model/air/forces.py): its inner loop written out is its coefficients.

``force_law(...).acceleration`` writes C_d(|v|) and C_L(S) out inline (the inner loop of every
path in air); this holds it equal, bit for bit, to the force law composed of the law's own
``drag_coefficient`` and ``lift_coefficient`` (the one definition of the two formulas), on
floats and on numpy arrays. A consistency test: the model against itself.
"""
import math

from hypothesis import given, settings, strategies as st
import numpy as np
from turtle_kick.files.config import load_section
from turtle_kick.model.air.forces import force_law, spin_axis_and_rate
from turtle_kick.model.ball import Ball

BALLS = [load_section(Ball, 'ball', name) for name in ('ball.yaml', 'ball_concrete.yaml')]


def _composed(law, ball, vx, vy, vz, ex, ey, ez, spin_rate, sqrt):
    """Return a = -k C_d |v| v + k C_L(S) |v| (e x v) - g z from the law's coefficients."""
    k, radius = ball.air_constant, ball.radius
    speed = sqrt(vx * vx + vy * vy + vz * vz)
    drag = k * law.drag_coefficient(speed) * speed
    lift = k * law.lift_coefficient(radius * spin_rate / (speed + 1e-300)) * speed
    return (lift * (ey * vz - ez * vy) - drag * vx,
            lift * (ez * vx - ex * vz) - drag * vy,
            lift * (ex * vy - ey * vx) - drag * vz - ball.gravity)


_COMPONENT = st.floats(-30.0, 30.0)


@settings(max_examples=300, deadline=None)
@given(velocity=st.tuples(_COMPONENT, _COMPONENT, _COMPONENT),
       spin=st.tuples(*[st.floats(-80.0, 80.0)] * 3), concrete=st.booleans())
def test_the_inline_acceleration_is_the_coefficients_composed_on_floats(velocity, spin,
                                                                        concrete):
    ball = BALLS[concrete]
    law = force_law(ball, math.exp, math.sqrt)
    axis, rate = spin_axis_and_rate(*spin, math.sqrt)
    assert law.acceleration(*velocity, *axis, rate) == _composed(law, ball, *velocity, *axis,
                                                                 rate, math.sqrt)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), concrete=st.booleans())
def test_the_inline_acceleration_is_the_coefficients_composed_on_arrays(seed, concrete):
    ball = BALLS[concrete]
    law = force_law(ball)
    rng = np.random.default_rng(seed)
    v = rng.uniform(-30.0, 30.0, (3, 40))
    v[:, 0] = 0.0                                            # a ball at rest
    axis, rate = spin_axis_and_rate(*rng.uniform(-80.0, 80.0, (3, 40)))
    got = law.acceleration(*v, *axis, rate)
    expected = _composed(law, ball, *v, *axis, rate, np.sqrt)
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)
