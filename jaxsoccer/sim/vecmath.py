"""Small array helpers shared by the physics, features and skills.

Every function is safe to differentiate: norms and directions of zero vectors return 0 (and
(1, 0) as direction) with finite gradients (the double-``where`` pattern), so no NaN leaks out of a
``jax.grad`` even at zero velocity or exact overlap. Angles are radians.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def float_dtype():
    """float64 when x64 is enabled, else float32 (the library default)."""
    return jnp.zeros(()).dtype if jax.config.jax_enable_x64 else jnp.float32


def safe_norm(v, axis=-1, keepdims=False):
    """Euclidean norm with gradient 0 (not NaN) at the zero vector."""
    s = jnp.sum(v * v, axis=axis, keepdims=keepdims)
    pos = s > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, s, 1.0)), 0.0)


def safe_unit(v, axis=-1, default=(1.0, 0.0)):
    """v / |v|, or ``default`` for the zero vector (finite gradients everywhere)."""
    n = safe_norm(v, axis=axis, keepdims=True)
    pos = n > 0
    d = jnp.asarray(default, dtype=v.dtype)
    return jnp.where(pos, v / jnp.where(pos, n, 1.0), d)


def norm_xy(x, y):
    """:func:`safe_norm` of the vectors (x, y) given as two arrays (the same formula; XLA may round
    the fused sum of a size-2 axis differently in the last bit). Under ``vmap`` a trailing axis of 2
    is the minor axis XLA's CPU loops vectorise along; planners with large per-game arrays keep x
    and y apart instead."""
    s = x * x + y * y
    pos = s > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, s, 1.0)), 0.0)


def unit_xy(x, y):
    """:func:`safe_unit` of the vectors (x, y) given as two arrays: (ux, uy); (1, 0) for the zero vector."""
    n = norm_xy(x, y)
    pos = n > 0
    m = jnp.where(pos, n, 1.0)
    return jnp.where(pos, x / m, 1.0), jnp.where(pos, y / m, 0.0)


def safe_atan2(y, x):
    """atan2 with atan2(0, 0) = 0 and a finite (zero) gradient there."""
    zero = (x == 0) & (y == 0)
    return jnp.where(zero, 0.0, jnp.arctan2(jnp.where(zero, 0.0, y), jnp.where(zero, 1.0, x)))


def vec_angle(v):
    """Direction of the 2-vectors in ``v[..., :2]`` (radians); 0 for the zero vector."""
    return safe_atan2(v[..., 1], v[..., 0])


def wrap_angle(a):
    """rcssserver's normalisation to [-pi, pi]: fmod by 2 pi when |a| > 2 pi, then one shift."""
    two_pi = 2.0 * jnp.pi
    a = jnp.where(jnp.abs(a) > two_pi, jnp.fmod(a, two_pi), a)
    a = jnp.where(a < -jnp.pi, a + two_pi, a)
    return jnp.where(a > jnp.pi, a - two_pi, a)


def polar(r, theta):
    """(r cos theta, r sin theta) stacked on a new last axis."""
    return jnp.stack([r * jnp.cos(theta), r * jnp.sin(theta)], axis=-1)


def rotate(v, theta):
    """Rotate the 2-vectors ``v[..., :2]`` by ``theta`` radians (counter-clockwise in x/y)."""
    c, s = jnp.cos(theta), jnp.sin(theta)
    return jnp.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def safe_pow(x, e):
    """x ** e for x >= 0 with 0 ** e = 0 and finite gradients at 0 (e > 0)."""
    pos = x > 0
    return jnp.where(pos, jnp.power(jnp.where(pos, x, 1.0), e), 0.0)


def deg2rad(d):
    return d * (jnp.pi / 180.0)


def rad2deg(r):
    return r * (180.0 / jnp.pi)
