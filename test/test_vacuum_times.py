"""The vacuum time to the floor and the bounce times: one definition each, floats and arrays."""
import math

from hypothesis import example, given, strategies as st
import numpy as np
from turtle_kick.model.ball.flight import bounce_spacing, fall_time, time_to_floor

G, R = 9.81, 0.11


@given(height=st.floats(0.0, 5.0), vz=st.floats(-20.0, 20.0))
@example(height=1e-18, vz=0.0)
def test_fall_time_is_the_later_root_on_floats_and_arrays(height, vz):
    t, speed = fall_time(height, vz, G, math.sqrt)
    assert t >= -1e-12 and speed >= 0
    assert abs(height + vz * t - 0.5 * G * t * t) < 1e-9 * (1.0 + height + abs(vz) * t)
    assert abs(vz - G * t + speed) < 1e-9 * (1.0 + abs(vz))          # arrives down at -s
    arrays = fall_time(np.array([height] * 2), np.array([vz] * 2), G)
    assert arrays[0][1] == t and arrays[1][1] == speed
    # The centre height R + height rounds: compare with the height the floor sees (a height of
    # 1e-18 is lost, and sqrt(2 g h) turns a 1e-16 m rounding into 4e-8 m/s).
    seen = (R + height) - R
    np.testing.assert_allclose(time_to_floor(R + height, vz, R, G),
                               fall_time(seen, vz, G, math.sqrt), atol=1e-9)


@given(vz=st.floats(0.5, 15.0), restitution=st.floats(0.3, 0.95), k=st.integers(1, 8))
def test_bounce_spacing_adds_up_the_arcs_on_floats_and_arrays(vz, restitution, k):
    """t_k = t_1 + c_k s_1 is the sum of the arcs 2 eps^j s_1 / g, j = 1 .. k - 1."""
    t1, s1 = fall_time(0.5, vz, G, math.sqrt)
    arcs = sum(2.0 * restitution ** j * s1 / G for j in range(1, k))
    spacing = bounce_spacing(restitution ** k, restitution, G)
    assert abs(spacing * s1 - arcs) < 1e-12 * (1.0 + arcs)
    assert bounce_spacing(np.array([restitution ** k]), restitution, G)[0] == spacing
