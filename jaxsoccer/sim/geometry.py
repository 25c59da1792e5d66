"""Shared geometry on arrays: HFO's open-angle search (goal opening, pass opening), distances and
nearest-player helpers. Used by the observation features and reusable by skills and scripted
players (shot / pass evaluation).

Units: metres and radians. Every function is pure, jittable and vectorised: points are arrays
``(..., 2)``, blocker sets are ``(..., K, 2)`` with a boolean mask ``(..., K)`` saying which
blockers exist (enabled / known / listed); leading axes broadcast. No Python loops over players,
no gathers: the interval algebra is written as dense ``K x K`` comparisons (K <= 11 in HFO).

HFO's open-angle routine (spec hfo.md section 2, "Open-angle routine"; LARG/HFO
``FeatureExtractor::calcLargestOpenAngle``): start from the single interval ``[a_lo, a_hi]`` of
*raw* ``atan2`` values (no wrap-around handling, as HFO does it), and for every blocker ``o`` with
``d_o = |o - p| < r_max`` remove ``[phi_o - w_o, phi_o + w_o]``, ``phi_o = atan2(o - p)``,
``w_o = atan2(0.5425, d_o)`` (half the default kickable area, 1.085 / 2). The result is the longest
remaining piece, 0 when nothing is left. HFO splits a list of intervals blocker by blocker and keeps
pieces of negative length (which never win); the longest positive piece of that procedure is exactly
the longest gap of the set difference, which is what :func:`largest_gap` computes densely.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import safe_norm

# Half of the default kickable area (player_size + kickable_margin + ball_size = 1.085 m): the
# half-width of a blocker in HFO's open-angle routine.
BLOCKER_HALF_WIDTH = 0.5425
GOAL_X = field.HALF_LENGTH
GOAL_HALF_WIDTH = field.GOAL_HALF_WIDTH


def atan2(y, x):
    """``atan2(y, x)`` in (-pi, pi] radians, computed from ``arctan`` of a ratio in [0, 1] with
    quadrant fixes: the same values as ``jnp.arctan2`` to rounding (signed zeros included, so
    ``atan2(-0., -1.) = -pi``), except ``atan2(0, 0) = 0`` with a finite gradient (like
    :func:`jaxsoccer.sim.vecmath.safe_atan2`). XLA's CPU ``atan2`` is about 15x slower than ``arctan``,
    and HFO's features need many directions, hence this form."""
    x = jnp.asarray(x)
    y = jnp.asarray(y)
    ax, ay = jnp.abs(x), jnp.abs(y)
    swap = ay > ax
    num = jnp.where(swap, ax, ay)
    den = jnp.where(swap, ay, ax)
    pos = den > 0
    a = jnp.arctan(num / jnp.where(pos, den, 1.0))
    a = jnp.where(swap, jnp.pi / 2 - a, a)
    a = jnp.where(jnp.signbit(x) & pos, jnp.pi - a, a)
    return jnp.where(jnp.signbit(y), -a, a)


def dist(a, b):
    """|a - b| over the last axis (metres), safe at zero."""
    return safe_norm(jnp.asarray(b) - jnp.asarray(a))


def direction(a, b):
    """Raw ``atan2`` direction (radians, in (-pi, pi]) of b seen from a; 0 when a == b."""
    d = jnp.asarray(b) - jnp.asarray(a)
    return atan2(d[..., 1], d[..., 0])


def largest_gap(a_lo, a_hi, lo, hi, active):
    """Longest piece of ``[a_lo, a_hi]`` minus the union of the intervals ``[lo_k, hi_k]`` with
    ``active_k`` (radians; 0 when nothing is left or a_lo >= a_hi).

    Shapes: ``a_lo, a_hi`` (...); ``lo, hi, active`` (..., K). Dense O(K^2) without sorting: every
    maximal gap ends at ``a_hi`` or at a blocker's lower end ``e`` (clipped to ``a_hi``), and then
    starts at ``max(a_lo, max{hi_k : lo_k < e})``; a candidate end inside a blocker gets a start
    beyond it, i.e. a negative length, which never wins.
    """
    a_lo, a_hi, lo, hi = (jnp.asarray(x) for x in (a_lo, a_hi, lo, hi))
    active = jnp.asarray(active, bool)
    K = max(lo.shape[-1], hi.shape[-1], active.shape[-1])
    batch = jnp.broadcast_shapes(a_lo.shape, a_hi.shape, lo.shape[:-1], hi.shape[:-1], active.shape[:-1])
    a_lo, a_hi = jnp.broadcast_to(a_lo, batch), jnp.broadcast_to(a_hi, batch)
    inf = jnp.asarray(jnp.inf, jnp.result_type(lo, hi, a_lo, a_hi))
    lo = jnp.where(active, jnp.broadcast_to(lo, batch + (K,)), inf)  # inactive: empty, never an end
    hi = jnp.where(active, jnp.broadcast_to(hi, batch + (K,)), -inf)
    ends = jnp.concatenate([jnp.minimum(lo, a_hi[..., None]), a_hi[..., None]], axis=-1)  # (..., K + 1)
    cover = jnp.max(jnp.where(lo[..., None, :] < ends[..., :, None], hi[..., None, :], -inf), axis=-1, initial=-inf)
    start = jnp.maximum(a_lo[..., None], cover)
    return jnp.maximum(jnp.max(ends - start, axis=-1), 0.0)


def blocker_intervals(p, blockers, mask, r_max=jnp.inf, half_width=BLOCKER_HALF_WIDTH):
    """The angular intervals HFO's blockers cover as seen from ``p``.

    ``p`` (..., 2); ``blockers`` (..., K, 2); ``mask`` (..., K); ``r_max`` (...) metres: only
    blockers strictly closer than ``r_max`` count. Returns ``(lo, hi, active)`` (..., K) with
    ``lo, hi = phi -+ atan2(half_width, d)`` in raw atan2 radians.
    """
    p = jnp.asarray(p)
    rel = jnp.asarray(blockers) - p[..., None, :]
    d = safe_norm(rel)
    phi = atan2(rel[..., 1], rel[..., 0])
    near = d > 0
    w = jnp.where(near, jnp.arctan(half_width / jnp.where(near, d, 1.0)), jnp.pi / 2)  # atan2(hw, d)
    active = jnp.asarray(mask, bool) & (d < jnp.asarray(r_max, d.dtype)[..., None])
    return phi - w, phi + w, active


def open_angle(p, a_lo, a_hi, blockers, mask, r_max=jnp.inf, half_width=BLOCKER_HALF_WIDTH):
    """HFO's open-angle routine (module docstring): the largest unblocked part (radians) of the raw
    direction interval ``[a_lo, a_hi]`` seen from ``p``, with the masked ``blockers`` closer than
    ``r_max`` (metres) each covering ``atan2(half_width, d)`` on both sides of its direction."""
    lo, hi, act = blocker_intervals(p, blockers, mask, r_max, half_width)
    return largest_gap(a_lo, a_hi, lo, hi, act)


def goal_interval(p, goal_x=GOAL_X, goal_half_width=GOAL_HALF_WIDTH):
    """Raw directions (radians) from ``p`` to the posts (goal_x, -w) and (goal_x, +w): HFO's
    ``[a_lo, a_hi]`` of the goal opening. The width is the whole angle the goal subtends."""
    p = jnp.asarray(p)
    dx = goal_x - p[..., 0]
    a_lo = atan2(-goal_half_width - p[..., 1], dx)
    a_hi = atan2(goal_half_width - p[..., 1], dx)
    return a_lo, a_hi


def goal_open(p, opponents, mask, *, goal_x=GOAL_X, goal_half_width=GOAL_HALF_WIDTH, half_width=BLOCKER_HALF_WIDTH):
    """HFO's largest open goal angle from ``p`` (radians, >= 0): the interval between the posts of
    the goal at x = ``goal_x`` (own frame; HFO always uses +52.5) minus every masked opponent (the
    goalie included), at any distance. ``p`` (..., 2), ``opponents`` (..., K, 2), ``mask`` (..., K)."""
    a_lo, a_hi = goal_interval(p, goal_x, goal_half_width)
    return open_angle(p, a_lo, a_hi, opponents, mask, jnp.inf, half_width)


def pass_open(p, q, opponents, mask, *, half_width=BLOCKER_HALF_WIDTH):
    """HFO's pass opening angle from passer ``p`` to receiver ``q`` (radians, in [0, pi/2]): the
    interval ``theta_q -+ pi/4`` (raw atan2, ``theta_q = atan2(q - p)``) minus the masked opponents
    strictly closer to the passer than the receiver is."""
    p = jnp.asarray(p)
    q = jnp.asarray(q)
    shape = jnp.broadcast_shapes(p.shape, q.shape)
    p, q = jnp.broadcast_to(p, shape), jnp.broadcast_to(q, shape)
    th = direction(p, q)
    r = dist(p, q)
    quarter = jnp.pi / 4
    return open_angle(p, th - quarter, th + quarter, opponents, mask, r, half_width)


def nearest_dist(p, others, mask, default=jnp.inf):
    """Distance (metres) from each ``p`` (..., 2) to the nearest masked point of ``others``
    (..., K, 2); ``default`` when none is masked."""
    d = safe_norm(jnp.asarray(others) - jnp.asarray(p)[..., None, :])
    return jnp.min(jnp.where(jnp.asarray(mask, bool), d, jnp.asarray(default, d.dtype)), axis=-1, initial=default)


def nearest_index(p, others, mask):
    """(index, distance) of the nearest masked point of ``others`` (..., K, 2) to ``p`` (..., 2);
    index -1 and distance inf when none is masked (ties: the lower index)."""
    d = safe_norm(jnp.asarray(others) - jnp.asarray(p)[..., None, :])
    m = jnp.asarray(mask, bool)
    dm = jnp.where(m, d, jnp.inf)
    i = jnp.argmin(dm, axis=-1)
    dmin = jnp.min(dm, axis=-1)
    return jnp.where(jnp.any(m, axis=-1), i, -1).astype(jnp.int32), dmin


def rank_select(key, mask, count):
    """One-hot selection ``(..., count, K)`` of the ``count`` masked entries with the smallest
    ``key`` (..., K), in increasing key order (ties keep index order); rows beyond the number of
    masked entries are all False. Apply with :func:`select` (dense, no gather).

    The order is one sort per call written as a dense counting sort: each entry's rank is the number
    of masked entries before it (K x K comparisons). For HFO's K <= 11 this is several times faster
    than ``argsort`` on CPU and maps to plain elementwise kernels on accelerators."""
    key = jnp.asarray(key)
    m = jnp.asarray(mask, bool)
    K = key.shape[-1]
    i = jnp.arange(K)
    kk = jnp.where(m, key, jnp.inf)
    ki, kj = kk[..., :, None], kk[..., None, :]
    before = m[..., None, :] & ((kj < ki) | ((kj == ki) & (i[None, :] < i[:, None])))
    rank = jnp.sum(before, axis=-1)  # (..., K)
    return (rank[..., None, :] == jnp.arange(count)[:, None]) & m[..., None, :]


def select(onehot, values, fill=0.0):
    """Rows of ``values`` (..., K, F) (or (..., K)) picked by a one-hot ``(..., N, K)``; ``fill``
    where a row selects nothing. Written as a masked sum (exact, no gather, no matmul precision
    issues)."""
    values = jnp.asarray(values)
    if values.ndim == onehot.ndim - 1:  # (..., K)
        picked = jnp.sum(jnp.where(onehot, values[..., None, :], 0), axis=-1)
        return jnp.where(jnp.any(onehot, axis=-1), picked, jnp.asarray(fill, values.dtype))
    picked = jnp.sum(jnp.where(onehot[..., None], values[..., None, :, :], 0), axis=-2)
    return jnp.where(jnp.any(onehot, axis=-1)[..., None], picked, jnp.asarray(fill, values.dtype))


__all__ = [
    "BLOCKER_HALF_WIDTH",
    "atan2",
    "dist",
    "direction",
    "largest_gap",
    "blocker_intervals",
    "open_angle",
    "goal_interval",
    "goal_open",
    "pass_open",
    "nearest_dist",
    "nearest_index",
    "rank_select",
    "select",
]
