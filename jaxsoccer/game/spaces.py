"""Small jittable spaces (Discrete, Box, Tuple), convertible to gymnasium spaces.

``sample(key)`` is a pure function usable under ``jit``/``vmap``; ``contains(x)`` returns a traced
boolean. Shapes are static Python tuples.
"""

from __future__ import annotations

from typing import Sequence
from typing import Tuple as TupleT

import jax
import jax.numpy as jnp
import numpy as np


class Discrete:
    """Integers 0 .. n-1, optionally one per controlled agent (``shape = (A,)``)."""

    def __init__(self, n: int, shape: TupleT[int, ...] = (), dtype=jnp.int32):
        if int(n) < 1:
            raise ValueError(f"Discrete space needs n >= 1, got {n}")
        self.n = int(n)
        self.shape = tuple(shape)
        self.dtype = dtype

    def sample(self, key, mask=None):
        """Uniform over 0..n-1; with a boolean ``mask`` (shape + (n,)) uniform over the allowed values."""
        if mask is None:
            return jax.random.randint(key, self.shape, 0, self.n, dtype=self.dtype)
        logits = jnp.where(mask, 0.0, -jnp.inf)
        return jax.random.categorical(key, logits, axis=-1).astype(self.dtype)

    def contains(self, x):
        x = jnp.asarray(x)
        return jnp.all((x >= 0) & (x < self.n)) & (x.shape == self.shape)

    def to_gymnasium(self):
        import gymnasium  # lazy: only the conversion needs it, the env does not

        if self.shape == ():
            return gymnasium.spaces.Discrete(self.n)
        return gymnasium.spaces.MultiDiscrete(np.full(self.shape, self.n))

    def __repr__(self):
        return f"Discrete({self.n}, shape={self.shape})"


class Box:
    """Real vectors in [low, high] (elementwise, broadcast to ``shape``)."""

    def __init__(self, low, high, shape: Sequence[int], dtype=jnp.float32):
        self.shape = tuple(shape)
        self.low = np.broadcast_to(np.asarray(low, np.float32), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, np.float32), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box space has low > high")
        self.dtype = dtype

    def sample(self, key):
        lo = jnp.asarray(np.where(np.isfinite(self.low), self.low, -1.0))
        hi = jnp.asarray(np.where(np.isfinite(self.high), self.high, 1.0))
        return jax.random.uniform(key, self.shape, self.dtype, lo, hi)

    def contains(self, x):
        x = jnp.asarray(x)
        return jnp.all((x >= self.low) & (x <= self.high)) & (x.shape == self.shape)

    def to_gymnasium(self):
        import gymnasium  # lazy: only the conversion needs it, the env does not

        return gymnasium.spaces.Box(self.low, self.high, self.shape, np.float32)

    def __repr__(self):
        return f"Box(shape={self.shape})"


class Tuple:
    """A tuple of spaces (e.g. a parameterised action: (Discrete action type, Box parameters))."""

    def __init__(self, spaces: Sequence):
        self.spaces = tuple(spaces)

    def sample(self, key):
        keys = jax.random.split(key, len(self.spaces))
        return tuple(s.sample(k) for s, k in zip(self.spaces, keys))

    def contains(self, x):
        return jnp.all(jnp.stack([s.contains(v) for s, v in zip(self.spaces, x)]))

    def to_gymnasium(self):
        import gymnasium  # lazy: only the conversion needs it, the env does not

        return gymnasium.spaces.Tuple([s.to_gymnasium() for s in self.spaces])

    def __repr__(self):
        return f"Tuple({', '.join(map(repr, self.spaces))})"
