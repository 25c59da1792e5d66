"""Cheap counter-based uniforms derived from a ``jax.random`` key.

Per-step random-number generation with threefry can cost more than the physics of a small game.
``uniforms(key, shape)`` hashes (key, counter) with two rounds of a 32-bit integer mixing function
(xor-shift / multiply, "lowbias32" constants): a handful of integer operations per number, enough
statistical quality for motion noise and tie-breaking, and still a pure function of the key (the
same key gives the same numbers). Not for cryptography or for statistics-grade Monte Carlo.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

_M1 = np.uint32(0x7FEB352D)
_M2 = np.uint32(0x846CA68B)
_GOLDEN = np.uint32(0x9E3779B9)


def _mix(x):
    x = x ^ (x >> 16)
    x = x * _M1
    x = x ^ (x >> 15)
    x = x * _M2
    return x ^ (x >> 16)


def key_words(key):
    """The two uint32 words of a raw (uint32[2]) or typed jax.random key."""
    if jnp.issubdtype(key.dtype, jax.dtypes.prng_key):
        key = jax.random.key_data(key)
    k = jnp.asarray(key).astype(jnp.uint32).reshape(-1)
    return k[0], k[-1]


def uniforms(key, shape, dtype=jnp.float32):
    """Uniforms in [0, 1) of ``shape`` from ``key`` (24 random bits each)."""
    n = int(np.prod(shape)) if len(shape) else 1
    k0, k1 = key_words(key)
    c = jnp.arange(n, dtype=jnp.uint32)
    x = _mix(c * _GOLDEN + k0)
    x = _mix(x ^ (k1 * _M2 + np.uint32(1)))
    u = (x >> 8).astype(jnp.float32) * np.float32(2.0**-24)
    return u.reshape(shape).astype(dtype)
