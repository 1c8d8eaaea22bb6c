"""lfmcts.Discrete and lfmcts.Box: Gymnasium's space conventions, with or without Gymnasium."""

import numpy as np
import pytest

import lfmcts
from lfmcts import spaces


def test_discrete_samples_are_contained():
    d = lfmcts.Discrete(15)
    assert d.n == 15 and d.shape == () and np.issubdtype(d.dtype, np.integer)
    d.seed(3)
    samples = [d.sample() for _ in range(200)]
    assert all(d.contains(s) for s in samples)
    assert set(int(s) for s in samples) == set(range(15))
    assert not d.contains(15) and not d.contains(-1) and not d.contains(1.5)


def test_discrete_seed_repeats_its_samples():
    a, b = lfmcts.Discrete(15, seed=5), lfmcts.Discrete(15, seed=5)
    assert [a.sample() for _ in range(20)] == [b.sample() for _ in range(20)]


def test_box_samples_are_contained():
    b = lfmcts.Box(low=-1.0, high=2.0, shape=(62,), dtype=np.float32)
    assert b.shape == (62,) and b.dtype == np.float32
    b.seed(7)
    for _ in range(50):
        x = b.sample()
        assert x.shape == (62,) and x.dtype == np.float32 and b.contains(x)
    assert not b.contains(np.full(62, 3.0, dtype=np.float32))
    assert not b.contains(np.zeros(61, dtype=np.float32))


def test_box_with_unbounded_sides_samples_within_its_bounds():
    b = lfmcts.Box(low=np.array([-np.inf, 0.0, -np.inf]), high=np.array([np.inf, np.inf, 0.0]))
    b.seed(1)
    assert all(b.contains(b.sample()) for _ in range(50))


def test_the_fallback_classes_are_used_without_gymnasium():
    if spaces._gym_spaces is None:
        assert lfmcts.Discrete is spaces._Discrete and lfmcts.Box is spaces._Box
    else:
        assert lfmcts.Discrete is spaces._gym_spaces.Discrete


def test_bad_spaces_raise():
    with pytest.raises(ValueError):
        spaces._Discrete(0)
    with pytest.raises(ValueError):
        spaces._Box(low=1.0, high=0.0, shape=(2,))
