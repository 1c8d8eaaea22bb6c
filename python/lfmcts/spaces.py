"""Discrete and Box spaces with Gymnasium's conventions, without Gymnasium.

Where gymnasium is importable, Discrete and Box are gymnasium.spaces.Discrete and
gymnasium.spaces.Box themselves. Otherwise they are the small classes below: n or shape,
dtype, seed(), sample() and contains(), as gymnasium.spaces documents them (Discrete with
start = 0; Box with scalar or array bounds, sampling uniformly within finite bounds).
"""

import numpy as np

try:
    import gymnasium.spaces as _gym_spaces
except ImportError:  # no Gymnasium here: the classes below
    _gym_spaces = None


class _Space:
    def __init__(self, shape, dtype, seed):
        self._shape = None if shape is None else tuple(shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self):
        return self._shape

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds the space's random generator (numpy's default_rng); returns [seed]."""
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class _Discrete(_Space):
    """The integers 0 .. n - 1."""

    def __init__(self, n, seed=None):
        n = int(n)
        if n <= 0:
            raise ValueError(f"Discrete: n = {n}: allowed n > 0")
        self.n = np.int64(n)
        self.start = np.int64(0)
        super().__init__((), np.int64, seed)

    def sample(self, mask=None):
        if mask is not None:
            allowed = np.flatnonzero(np.asarray(mask, dtype=np.int8))
            if allowed.size == 0:
                return self.start
            return np.int64(self.np_random.choice(allowed))
        return np.int64(self.np_random.integers(self.n))

    def contains(self, x):
        if isinstance(x, (int, np.integer)):
            v = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.integer):
            v = int(x)
        else:
            return False
        return 0 <= v < self.n

    def __repr__(self):
        return f"Discrete({self.n})"

    def __eq__(self, other):
        return isinstance(other, _Discrete) and self.n == other.n


class _Box(_Space):
    """The numbers low <= x <= high, elementwise, of one shape and dtype."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        shape = (int(shape),) if np.isscalar(shape) else tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low > high somewhere: allowed low <= high")
        super().__init__(shape, dtype, seed)

    def sample(self):
        low = self.low.astype(np.float64)
        high = self.high.astype(np.float64)
        if np.issubdtype(self.dtype, np.integer):
            high = high + 1  # integers() excludes its upper end
        # Unbounded sides: a normal or exponential spread, as Gymnasium samples them.
        out = np.empty(self.shape, dtype=np.float64)
        lo_inf, hi_inf = np.isinf(low), np.isinf(high)
        both = lo_inf & hi_inf
        lower_only = ~lo_inf & hi_inf
        upper_only = lo_inf & ~hi_inf
        bounded = ~lo_inf & ~hi_inf
        rng = self.np_random
        out[both] = rng.normal(size=both.sum())
        out[lower_only] = low[lower_only] + rng.exponential(size=lower_only.sum())
        out[upper_only] = high[upper_only] - rng.exponential(size=upper_only.sum())
        if np.issubdtype(self.dtype, np.integer):
            out[bounded] = rng.integers(low[bounded], high[bounded])
        else:
            out[bounded] = rng.uniform(low[bounded], high[bounded])
        return out.astype(self.dtype)

    def contains(self, x):
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(
            np.can_cast(x.dtype, self.dtype)
            and x.shape == self.shape
            and np.all(x >= self.low)
            and np.all(x <= self.high)
        )

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (
            isinstance(other, _Box)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )


if _gym_spaces is not None:
    Discrete = _gym_spaces.Discrete
    Box = _gym_spaces.Box
else:
    Discrete = _Discrete
    Box = _Box
