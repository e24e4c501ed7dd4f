"""The colour convention: sRGB as written, linear light for shading and linear-by-convention formats."""

import numpy as np
from hypothesis import given, strategies as st

from charli.colour import linear_to_srgb, srgb_to_linear, srgb_to_linear_rgb


def test_the_ends_and_the_middle_grey_of_srgb():
    assert srgb_to_linear(0.0) == 0.0
    assert srgb_to_linear(1.0) == 1.0
    # sRGB 0.5 is about 21.4 % of the light (IEC 61966-2-1), not 50 %
    assert abs(srgb_to_linear(0.5) - 0.21404114) < 1e-7
    assert abs(linear_to_srgb(0.18) - 0.46135612) < 1e-7


def test_the_toe_is_linear():
    assert srgb_to_linear(0.04) == 0.04 / 12.92
    assert linear_to_srgb(0.003) == 0.003 * 12.92


def test_arrays_keep_their_shape_and_tuples_become_floats():
    a = np.linspace(0, 1, 12).reshape(3, 4)
    assert srgb_to_linear(a).shape == (3, 4)
    rgb = srgb_to_linear_rgb((1.0, 0.5, 0.0))
    assert isinstance(rgb, tuple) and all(isinstance(x, float) for x in rgb)
    assert rgb[0] == 1.0 and rgb[2] == 0.0


# subnormals excluded: 5e-324 / 12.92 underflows to 0, whose sign is no fault of the curves
@given(st.floats(-4, 4, allow_nan=False, allow_subnormal=False))
def test_the_two_curves_are_inverse_and_keep_the_sign(x):
    assert abs(linear_to_srgb(srgb_to_linear(x)) - x) <= 1e-12 * max(1.0, abs(x))
    assert np.sign(srgb_to_linear(x)) == np.sign(x)


@given(st.floats(0, 1), st.floats(0, 1))
def test_both_curves_are_monotonic(a, b):
    lo, hi = min(a, b), max(a, b)
    assert srgb_to_linear(lo) <= srgb_to_linear(hi)
    assert linear_to_srgb(lo) <= linear_to_srgb(hi)
