"""Contacts: ball-player and player-player overlap resolution (physics spec section 8.1) and the
goal-post bounce (section 8.2)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer.sim import field
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import (
    polar,
    safe_norm,
    safe_unit,
)


def _separation_eps(dtype):
    # rcssserver separates touching objects by 1e-10 m; in float32 that is below the rounding of a
    # position (about 4e-6 m at 50 m), so the overlap test would keep firing. 1e-5 m is far below
    # every tolerance and keeps separated objects separated.
    return 1e-10 if jnp.dtype(dtype) == jnp.float64 else 1e-5


def resolve_collisions(pos, vel, radius, enabled, iters: int, force=None, u_sep=None, *, early_exit: bool = True, active=None):
    """Spec section 8.1 on N objects (index 0 is the ball by convention, but nothing depends on it).

    ``pos``, ``vel`` (N, 2); ``radius``, ``enabled`` (N,). ``force`` (N, N) bool marks pairs that
    count as overlapping in the first iteration even when exactly touching (the catch-time touch,
    spec 7.3). ``u_sep`` (N,) uniforms pick the separation direction of exactly coincident pairs
    (measure zero; without it the direction is +x). ``active`` (scalar bool) skips the whole
    resolution when false.

    The server repeats "find overlaps, move every overlapping object to the mean of its separation
    targets" up to ``iters`` times and stops after an iteration without overlap. ``early_exit=True``
    checks for overlap before each iteration and stops when there is none (under ``vmap`` the batch
    runs as many iterations as its worst world needs, usually zero); ``early_exit=False`` always
    runs ``iters`` iterations, which gives the same result (an iteration without overlap changes
    nothing) and supports reverse-mode autodiff. Returns the new positions, the velocities
    (``v <- -0.1 v`` once for every object that collided) and the (N, N) matrix of pairs that
    collided in any iteration.
    """
    N = pos.shape[0]
    dt = pos.dtype
    eye = jnp.eye(N, dtype=bool)
    R = radius[:, None] + radius[None, :]
    h = R / 2 + _separation_eps(dt)
    pair_ok = enabled[:, None] & enabled[None, :] & ~eye
    forced = jnp.zeros((N, N), bool) if force is None else (force & pair_ok)
    go = jnp.asarray(True) if active is None else jnp.asarray(active)
    # Separation direction for coincident pairs, antisymmetric: u_ji = -u_ij.
    if u_sep is None:
        theta = jnp.zeros((N, N), dt)
    else:
        a = u_sep[:, None] + 0.6180339887 * u_sep[None, :]
        theta = (2.0 * (a - jnp.floor(a)) - 1.0) * jnp.pi
    upper = jnp.triu(jnp.ones((N, N), bool), 1)
    theta = jnp.where(upper, theta, theta.T + jnp.pi)
    rand_dir = polar(jnp.ones_like(theta), theta)

    def overlaps(p, first, k):
        pair_ok, R, _, _, go = k
        D = p[:, None, :] - p[None, :, :]
        over = pair_ok & (jnp.sum(D * D, -1) < R * R)
        if first is not False:  # (a static False reads nothing from outside: see run below)
            over = over | (forced & first)
        return over & go, D

    def separate(p, over, D, k):
        _, _, h, rand_dir, _ = k
        d = safe_norm(D)
        coincident = d < 2e-10
        u = jnp.where(coincident[..., None], rand_dir, D / jnp.where(coincident, 1.0, d)[..., None])
        target = (p[:, None, :] + p[None, :, :]) / 2 + h[..., None] * u
        w = over.astype(dt)
        cnt = jnp.sum(w, 1)
        tot = jnp.sum(w[..., None] * target, 1)
        hit = cnt > 0
        return jnp.where(hit[:, None], tot / jnp.where(hit, cnt, 1.0)[:, None], p)

    consts = (pair_ok, R, h, rand_dir, go)
    marked0 = jnp.zeros((N, N), bool)
    if early_exit:
        over0, D0 = overlaps(pos, True, consts)

        def run(x):  # everything the loop reads is passed in (sparse_cond's rule needs it so)
            p, over, D, k = x

            def cond(c):
                i, _, _, over, _ = c
                return (i < iters) & jnp.any(over)

            def wbody(c):
                i, p, marked, over, D = c
                p = separate(p, over, D, k)
                nover, nD = overlaps(p, False, k)
                return i + 1, p, marked | over, nover, nD

            _, p, marked, _, _ = jax.lax.while_loop(cond, wbody, (jnp.asarray(0), p, jnp.zeros((N, N), bool), over, D))
            return p, marked

        # Under vmap only the worlds with an overlap run the loop (the others would run zero
        # iterations: same result), so a batch pays for its few colliding worlds, not for all.

        pos, marked = sparse_cond(jnp.any(over0), run, lambda x: (x[0], jnp.zeros((N, N), bool)), (pos, over0, D0, consts))
    else:

        def fbody(i, c):
            p, marked = c
            over, D = overlaps(p, i == 0, consts)
            return separate(p, over, D, consts), marked | over

        pos, marked = jax.lax.fori_loop(0, iters, fbody, (pos, marked0))
    collided = jnp.any(marked, 1)
    vel = jnp.where(collided[:, None], -0.1 * vel, vel)
    return pos, vel, marked


def _nearest_post(p, goal_width):
    """Centre of the post in the object's quadrant (x <= 0 left, y <= 0 negative)."""
    px = field.HALF_LENGTH - field.GOAL_POST_RADIUS
    py = goal_width / 2 + field.GOAL_POST_RADIUS
    return jnp.stack([jnp.where(p[..., 0] <= 0, -px, px), jnp.where(p[..., 1] <= 0, -py, py) + 0 * p[..., 1]], -1)


def _segment_circle(p, q, c, r):
    """First crossing of segment p->q into the circle (c, r): (hit, t in (0, 1])."""
    d = q - p
    f = p - c
    a = jnp.sum(d * d, -1)
    b = jnp.sum(f * d, -1)
    cc = jnp.sum(f * f, -1) - r * r
    disc = b * b - a * cc
    ok = (disc > 0) & (a > 0)
    sq = jnp.sqrt(jnp.where(ok, disc, 0.0))
    t = (-b - sq) / jnp.where(ok, a, 1.0)
    hit = ok & (t > 0) & (t <= 1)
    return hit, t


def post_bounce(p, v, radius, goal_width):
    """Spec section 8.2 for N objects at once: push out of an overlapped post (reflecting v), then
    one reflection of the straight move p -> p + v at the first post it hits. Returns the end point
    of the move (``p + v`` unless a post was hit), the possibly redirected velocity and a hit flag.
    """
    R = radius + field.GOAL_POST_RADIUS
    c = _nearest_post(p, goal_width)
    f = p - c
    df = safe_norm(f)
    inside = df < R
    u = safe_unit(f)
    p1 = jnp.where(inside[:, None], c + (R * 1.000001)[:, None] * u, p)
    n_in = -u
    v1 = jnp.where(inside[:, None], v - 2.0 * jnp.sum(v * n_in, -1, keepdims=True) * n_in, v)
    q = p1 + v1
    c1 = _nearest_post(p1, goal_width)
    c2 = _nearest_post(q, goal_width)
    hit1, t1 = _segment_circle(p1, q, c1, R)
    other = jnp.any(c2 != c1, -1)
    hit2, t2 = _segment_circle(p1, q, c2, R)
    hit2 = hit2 & other & ~hit1
    hit = hit1 | hit2
    t = jnp.where(hit1, t1, t2)
    ch = jnp.where(hit1[:, None], c1, c2)
    ip = p1 + t[:, None] * (q - p1)
    n = safe_unit(ch - ip)
    rem = q - ip
    rem = rem - 2.0 * jnp.sum(rem * n, -1, keepdims=True) * n
    start = ip - 1e-10 * n
    end = jnp.where(hit[:, None], start + rem, q)
    vout = jnp.where(hit[:, None], safe_norm(v1)[:, None] * safe_unit(rem), v1)
    return end, vout, inside | hit
