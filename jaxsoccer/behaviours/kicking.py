"""Kick planning: the kick rate, kicks that produce a wanted ball acceleration, and ``smart_kick``
(up to three kicks through the kick table's intermediate ball states around the body)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import cmd_kick, cmd_none, first_of, own_state, team_sets
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import norm_xy, polar, rad2deg, safe_norm, safe_unit, unit_xy, vec_angle, wrap_angle


def kick_rate(ctx, i, fr=None):
    """(rate per power unit, largest acceleration) of a kick now (spec physics 7.1); 0 if the ball
    is not within the server's kickable area."""
    fr = ctx.frame(i) if fr is None else fr
    pp = ctx.pp
    r = fr.ball_pos - fr.pos[i]
    dist = safe_norm(r)
    dir_diff = jnp.abs(wrap_angle(vec_angle(r) - fr.body[i]))
    dist_ball = dist - ctx.psize[i] - pp.ball_size
    rate = ctx.kpr[i] * (1.0 - 0.25 * dir_diff / jnp.pi - 0.25 * dist_ball / ctx.kmargin[i])
    rate = jnp.where(dist <= ctx.kick_area[i], jnp.maximum(rate, 0.0), 0.0)
    return rate, jnp.minimum(pp.maxpower * rate, pp.ball_accel_max)


def kick_accel_cmd(ctx, i, accel_own, ok=True, fr=None):
    """KICK producing the ball acceleration ``accel_own`` (own frame, m/cycle^2), power clipped."""
    fr = ctx.frame(i) if fr is None else fr
    rate, _ = kick_rate(ctx, i, fr)
    power = jnp.clip(safe_norm(accel_own) / jnp.maximum(rate, 1e-6), 0.0, ctx.pp.maxpower)
    return cmd_kick(power, rad2deg(wrap_angle(vec_angle(accel_own) - fr.body[i])), ok)


def max_speed_along(vb, u, amax, smax):
    """Largest s with |s u - vb| <= amax (the kick can give the ball velocity s u), capped at smax;
    0 when the direction is unreachable. Broadcasts over leading axes of ``u`` / ``amax``."""
    vu = jnp.sum(vb * u, -1)
    disc = amax**2 - jnp.sum(vb * vb, -1) + vu**2
    s = vu + jnp.sqrt(jnp.maximum(disc, 0.0))
    return jnp.where(disc >= 0, jnp.clip(s, 0.0, smax), 0.0)


# the kick table (spec 4.1, librcsc's KickTable): intermediate ball states on three rings around
# the body, radius player_size + ball_size + kickable_margin x RING, with RING_POINTS points each
RINGS = (0.3, 0.5, 0.7)
RING_POINTS = (8, 12, 15)
_STATES = np.concatenate(
    [np.stack([np.full(n, r), np.deg2rad(np.arange(n) * 360.0 / n - 180.0)], -1) for r, n in zip(RINGS, RING_POINTS)]
)  # (35, 2): ring factor, direction relative to the body (rad)
N_STATES = len(_STATES)


def _opponent_penalty(ctx, i, pts, t):
    """Spec 4.1's penalties of intermediate ball positions ``pts`` (..., 2, own frame) reached at
    cycle ``t``: -600 if an opponent could kick the ball there next cycle, -500 if it could tackle
    it there, -300 if it could tackle it a cycle later (opponents drift with their velocity)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    _, _, oi, ov = team_sets(ctx, i)
    decay = ctx.decay[oi]
    opp = fr.pos[oi] + fr.vel[oi] * ((1.0 - decay**t) / (1.0 - decay))[:, None]  # (O, 2)
    d = safe_norm(pts[..., None, :] - opp)  # (..., O)
    speed = jnp.broadcast_to(jnp.asarray(pp.player_speed_max), (ctx.num_players,))[oi]
    kick = jnp.any(ov & (d < ctx.kick_area[oi] + speed), -1)
    tackle = jnp.any(ov & (d < pp.tackle_dist), -1)
    tackle_next = jnp.any(ov & (d < pp.tackle_dist + speed), -1)
    return 600.0 * kick + 500.0 * tackle + 300.0 * (tackle_next & ~tackle)


def _clear_xy(ax, ay, bx, by, cx, cy, radius):
    """:func:`_clear_of_body` with x / y apart."""
    abx, aby = bx - ax, by - ay
    t = jnp.clip(((cx - ax) * abx + (cy - ay) * aby) / jnp.maximum(abx * abx + aby * aby, 1e-9), 0.0, 1.0)
    return norm_xy(ax + abx * t - cx, ay + aby * t - cy) >= radius


def _clear_of_body(a, b, centre, radius):
    """The ball's straight move from ``a`` to ``b`` keeps ``radius`` from the player at ``centre``."""
    ab = b - a
    t = jnp.clip(jnp.sum((centre - a) * ab, -1) / jnp.maximum(jnp.sum(ab * ab, -1), 1e-9), 0.0, 1.0)
    return safe_norm(a + ab * t[..., None] - centre) >= radius


def _release(vx, vy, ax, ay, rate, amax, tx, ty, speed, smax):
    """(reachable speed, release power) of smart_kick's final kick from (ax, ay) towards (tx, ty)
    with the ball moving at (vx, vy); x / y apart, so that the (S, S) arrays have no minor axis of 2."""
    ux, uy = unit_xy(tx - ax, ty - ay)
    vu = vx * ux + vy * uy
    disc = amax**2 - (vx * vx + vy * vy) + vu**2
    s = jnp.where(disc >= 0, jnp.clip(vu + jnp.sqrt(jnp.maximum(disc, 0.0)), 0.0, smax), 0.0)
    r = jnp.minimum(speed, s)
    power = norm_xy(r * ux - vx, r * uy - vy) / jnp.maximum(rate, 1e-6)
    return s, power


def _score(s, power, n_kicks, threat, speed, speed_thr):
    """Spec 4.1's score of a kick sequence of ``n_kicks`` (static) releasing at speed ``s``."""
    short = jnp.maximum(speed - s, 0.0)
    miss = jnp.where((n_kicks == 1) & (s >= speed_thr), 50.0, 10000.0 + 100000.0 * short)
    out = 1000.0 - jnp.where(s < speed, miss, 0.0) - 0.5 * power - threat
    if n_kicks > 1:
        out = out - (50.0 if n_kicks == 2 else 200.0) - jnp.where(power > 94.0, 75.0, jnp.where(power > 90.0, 25.0, 0.0))
    return out


def _three_kicks(x):
    """(release speeds, scores), both (S, S), of the three-kick sequences through states j then k."""
    c1x, c1y, c2x, c2y, w1, ok1, rate_s, amax_s, th1, th2, mid, body_r, bd, smax, tx, ty, speed, speed_thr = x
    w2x, w2y = c2x[None, :] - c1x[:, None], c2y[None, :] - c1y[:, None]
    a2x, a2y = w2x - (w1[:, 0] * bd)[:, None], w2y - (w1[:, 1] * bd)[:, None]
    ok2 = (
        ok1[:, None]
        & (norm_xy(a2x, a2y) <= amax_s[:, None])
        & (norm_xy(w2x, w2y) <= smax)
        & _clear_xy(c1x[:, None], c1y[:, None], c2x[None, :], c2y[None, :], mid[0], mid[1], body_r)
    )
    s_3, pw_3 = _release(w2x * bd, w2y * bd, c2x[None, :], c2y[None, :], rate_s[None, :], amax_s[None, :], tx, ty, speed, smax)
    return s_3, jnp.where(ok2, _score(s_3, pw_3, 3, th1[:, None] + th2[None, :], speed, speed_thr), -jnp.inf)


def smart_kick(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """Spec 4.1 smart_kick (see :func:`smart_kick_info`)."""
    return smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks)[0]


def smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """(command, multi) of spec 4.1 ``smart_kick`` (librcsc ``Body_SmartKick`` over its kick
    table) towards ``target_world`` (world frame, m) with first speed ``speed`` (m/cycle, capped
    at ball_speed_max), successful (ok) if the best sequence reaches at least ``speed_thr``.

    Sequences of up to ``max_kicks`` kicks: release now; or move the ball to one of the 35 table
    states around the body (the player drifting with its velocity), then release; or through two
    states, then release. The ball's velocity carries over between kicks and each kick is limited
    by the kick rate where the ball then lies; a move may not pass through the player's body.
    States may lie behind the player, away from the target. Score: 1000; a release below
    ``speed``: -10000 - 100000 x shortfall, or -50 for a single kick reaching ``speed_thr``;
    -50 for 2 kicks, -200 for 3; multi-kick release power above 94: -75 (above 90: -25);
    -0.5 x release power; the opponents' threat to intermediate positions (:func:`_opponent_penalty`).
    The first kick of the best sequence is executed; ``multi`` says it is the first of several
    (the scripted players continue it next cycle). No command (ok False) when the ball is not
    kickable (HFO's 1.03 m test)."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    tgt = target_world * fr.sign
    b, vb = fr.ball_pos, fr.ball_vel
    smax = jnp.asarray(pp.ball_speed_max, dt)
    speed = jnp.minimum(jnp.asarray(speed, dt), smax)
    bd = pp.ball_decay
    d = ctx.decay[i]
    rate0, amax0 = kick_rate(ctx, i, fr)
    # the table's states at cycles 1 and 2, and the kick rate there
    ring = jnp.asarray(_STATES[:, 0], dt)
    rel = jnp.asarray(_STATES[:, 1], dt)
    rad = ctx.psize[i] + pp.ball_size + ctx.kmargin[i] * ring
    off = polar(rad, body + rel)  # (S, 2)
    p1, p2 = p + v, p + v + v * d
    c1, c2 = p1 + off, p2 + off
    rate_s = ctx.kpr[i] * (1.0 - 0.25 * jnp.abs(rel) / jnp.pi - 0.25 * (rad - ctx.psize[i] - pp.ball_size) / ctx.kmargin[i])
    amax_s = jnp.minimum(pp.maxpower * rate_s, pp.ball_accel_max)
    body_r = ctx.psize[i] + pp.ball_size

    tx, ty = tgt[0], tgt[1]
    release = lambda vx, vy, ax, ay, rate, amax: _release(vx, vy, ax, ay, rate, amax, tx, ty, speed, smax)

    # one kick
    s_1, pw_1 = release(vb[0], vb[1], b[0], b[1], rate0, amax0)
    # two kicks: to state j, release from there
    w1 = c1 - b
    a1 = w1 - vb
    # a Python int max_kicks leaves out the sequences it excludes (same result, less work)
    static_max = max_kicks if isinstance(max_kicks, int) else 3
    neg = lambda shape: jnp.full(shape, -jnp.inf, dt)
    S = N_STATES

    score = lambda s, power, n_kicks, threat: _score(s, power, n_kicks, threat, speed, speed_thr)
    sc1 = score(s_1, pw_1, 1, 0.0)
    s_2, s_3 = jnp.zeros((S,), dt), jnp.zeros((S, S), dt)
    sc2, sc3 = neg((S,)), neg((S, S))
    c1x, c1y, c2x, c2y = c1[:, 0], c1[:, 1], c2[:, 0], c2[:, 1]
    if static_max >= 2:
        ok1 = (safe_norm(a1) <= amax0) & (safe_norm(w1) <= smax) & _clear_of_body(b, c1, 0.5 * (p + p1), body_r)
        s_2, pw_2 = release(w1[:, 0] * bd, w1[:, 1] * bd, c1x, c1y, rate_s, amax_s)
        th1 = _opponent_penalty(ctx, i, c1, 1.0)
        sc2 = jnp.where(ok1 & (max_kicks >= 2), score(s_2, pw_2, 2, th1), -jnp.inf)
    if static_max >= 3:
        # three kicks: to state j, then state k, release from k ((S, S) arrays, x / y apart). A
        # three-kick sequence scores at most 1000 - 200 = 800 (every other term is a penalty), and
        # the argmax below prefers shorter sequences on ties, so the (S, S) stage can change the
        # choice only where no shorter sequence scores 800 or more: it runs there alone (exact).
        th2 = _opponent_penalty(ctx, i, c2, 2.0)
        x3 = (
            c1x,
            c1y,
            c2x,
            c2y,
            w1,
            ok1,
            rate_s,
            amax_s,
            th1,
            th2,
            0.5 * (p1 + p2),
            body_r,
            jnp.asarray(bd, dt),
            smax,
            tx,
            ty,
            speed,
            jnp.asarray(speed_thr, dt),
        )
        need3 = (jnp.maximum(sc1, jnp.max(sc2)) < 800.0) & (max_kicks >= 3)
        none3 = lambda x: (jnp.zeros((N_STATES, N_STATES), x[0].dtype), jnp.full((N_STATES, N_STATES), -jnp.inf, x[0].dtype))
        s_3, sc3 = sparse_cond(need3, _three_kicks, none3, x3, chunk=8, dense=ctx.dense)  # small chunks: it runs inside the planners' own chunks of 64
    k2, k3 = jnp.argmax(sc2), jnp.argmax(sc3.reshape(-1))
    best = jnp.argmax(jnp.stack([sc1, sc2[k2], sc3.reshape(-1)[k3]]))
    j3 = k3 // N_STATES
    reach = jnp.stack([s_1, s_2[k2], s_3.reshape(-1)[k3]])[best]
    ok = reach >= speed_thr
    a_now = jnp.stack([jnp.minimum(speed, s_1) * safe_unit(tgt - b) - vb, a1[k2], a1[j3]])[best]
    cmd = kick_accel_cmd(ctx, i, a_now, ok, fr)
    kickable = ctx.kickable[i]
    out = first_of([(~kickable, cmd_none(False, dt))], cmd)
    return out, kickable & (best > 0) & ok
