import numpy as np
import pytest

from dwatune.planners.shared.velocity import velocity_samples


def test_single_sample_when_min_equals_max() -> None:
    assert velocity_samples(0.3, 0.3, 20).tolist() == [0.3]


def test_endpoints_and_count() -> None:
    s = velocity_samples(0.0, 0.125, 3)
    assert s.tolist() == [0.0, 0.0625, 0.125]
    s = velocity_samples(-1.0, 1.0, 20)
    assert s[0] == -1.0
    assert s[-1] == 1.0


def test_zero_inserted_between_negative_and_positive() -> None:
    s = velocity_samples(-0.1, 0.1, 10)
    assert s.shape == (11,)
    assert 0.0 in s.tolist()
    assert np.all(np.diff(s) > 0)
    theta = velocity_samples(-0.16, 0.16, 20)
    assert theta.shape == (21,)


def test_no_zero_when_a_sample_is_zero() -> None:
    assert velocity_samples(-1.0, 1.0, 3).tolist() == [-1.0, 0.0, 1.0]


def test_n_below_two_gives_two() -> None:
    assert velocity_samples(0.0, 1.0, 1).tolist() == [0.0, 1.0]
    assert velocity_samples(0.0, 1.0, 0).tolist() == [0.0, 1.0]


def test_max_never_lost_to_rounding() -> None:
    s = velocity_samples(0.1, 0.7, 7)
    assert s[-1] == 0.7
    assert s.shape == (7,)


def test_accumulated_like_the_original() -> None:
    step = (0.7 - 0.1) / 6
    expected = [0.1]
    for _ in range(5):
        expected.append(expected[-1] + step)
    assert velocity_samples(0.1, 0.7, 7).tolist()[:6] == expected


def test_reversed_range_steps_down() -> None:
    s = velocity_samples(0.5, 0.1, 3)
    assert s.tolist() == pytest.approx([0.5, 0.3, 0.1])
    assert s[-1] == 0.1
