"""Defensive behaviours (hfo.md 4.4 and seed 001's thesis): REDUCE_ANGLE_TO_GOAL, DEFEND_GOAL,
MARK_PLAYER, GO_TO_BALL / DEFEND_GOAL of the thesis, and BLOCK."""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import BIG, GOAL_HW, GOAL_X, cmd_none, cmd_tackle, first_of, own_state, select, with_ok
from jaxsoccer.behaviours.formation import home_and_power
from jaxsoccer.behaviours.high_level import tackle_choice
from jaxsoccer.behaviours.movement import go_to, intercept, team_reach, turn_cmd
from jaxsoccer.sim.vecmath import deg2rad, safe_norm, safe_unit, vec_angle, wrap_angle


def reduce_angle_to_goal(ctx, i):
    """REDUCE_ANGLE_TO_GOAL (spec 4.4): a point 10 % of the way from the ball towards the own goal,
    centred in the largest open gap between the posts and the blocking teammates; go_to(., 0.25, 100)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    P = ctx.num_players
    idx = jnp.arange(P)
    p1 = jnp.asarray([-GOAL_X, GOAL_HW], dt)
    p2 = jnp.asarray([-GOAL_X, -GOAL_HW], dt)
    mates = (ctx.side == ctx.side[i]) & (idx != i) & ctx.world.enabled
    q = fr.pos

    def cross(o, a, c):
        return (a[..., 0] - o[..., 0]) * (c[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (c[..., 0] - o[..., 0])

    # strictly inside the triangle (b, p1, p2)
    c1, c2, c3 = cross(b, p1, q), cross(p1, p2, q), cross(p2, b, q)
    inside = ((c1 > 0) & (c2 > 0) & (c3 > 0)) | ((c1 < 0) & (c2 < 0) & (c3 < 0))
    blk = mates & (q[:, 0] < b[0]) & inside
    pts = jnp.concatenate([p2[None], q, p1[None]], 0)  # (P + 2, 2)
    key = jnp.concatenate([jnp.asarray([-BIG], dt), jnp.where(blk, q[:, 1], BIG * 2), jnp.asarray([BIG], dt)])
    order = jnp.argsort(key)
    sp = pts[order]
    sk = key[order]
    n_valid = 2 + jnp.sum(blk)
    ang = vec_angle(sp - b)
    gap = jnp.abs(wrap_angle(ang[1:] - ang[:-1]))
    pair_ok = jnp.arange(P + 1) < n_valid - 1
    k = jnp.argmax(jnp.where(pair_ok, gap, -1.0))
    q1, q2 = sp[k], sp[k + 1]
    e1 = 0.1 * q1 + 0.9 * b
    e2 = 0.1 * q2 + 0.9 * b
    d1 = jnp.sum((e1 - b) ** 2)
    d2 = jnp.sum((e2 - b) ** 2)
    r = d2 / jnp.maximum(d1 + d2, 1e-9)
    tgt = r * e1 + (1.0 - r) * e2
    del sk
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def defend_goal(ctx, i):
    """DEFEND_GOAL (spec 4.4): on the goal-area line x' = -47 between y = -+7.01, sliding towards the
    ball's side; go_to(., 0.25, 100)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    p1 = jnp.asarray([-47.0, GOAL_HW], dt)
    p2 = jnp.asarray([-47.0, -GOAL_HW], dt)
    d1 = jnp.sum((p1 - b) ** 2)
    d2 = jnp.sum((p2 - b) ** 2)
    r = d2 / jnp.maximum(d1 + d2, 1e-9)
    tgt = r * p1 + (1.0 - r) * p2
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def mark_player(ctx, i, opp):
    """MARK_PLAYER(opponent slot) (spec 4.4): the kicker is the opponent within 5 m of the ball
    farthest from the agent (preferring one other than ``opp``); target = m + 0.1 (kicker - m);
    go_to(., 0.25, 100). No command (ok False) if ``opp`` is invalid, no kicker exists or
    ``opp`` is the kicker."""
    fr, p, v, body = own_state(ctx, i)
    P = ctx.num_players
    idx = jnp.arange(P)
    opp = jnp.asarray(opp, jnp.int32)
    oc = jnp.clip(opp, 0, P - 1)
    opps = (ctx.side != ctx.side[i]) & ctx.world.enabled
    valid_u = (opp >= 0) & (opp < P) & opps[oc]
    near_ball = opps & (safe_norm(fr.pos - fr.ball_pos) < 5.0)
    dself = safe_norm(fr.pos - p)
    other = near_ball & (idx != oc)
    kick_idx = jnp.where(jnp.any(other), jnp.argmax(jnp.where(other, dself, -1.0)), oc)
    has_kicker = jnp.any(other) | near_ball[oc]
    is_u = ~jnp.any(other)
    m = fr.pos[oc]
    tgt = m + 0.1 * (fr.pos[kick_idx] - m)
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    good = valid_u & has_kicker & ~is_u
    c = select(good, c, cmd_none(False, p.dtype))
    return with_ok(c, (c.ok & good) | ctx.world.coll_post[i])


def go_to_ball_thesis(ctx, i):
    """Seed 001's GO_TO_BALL: tackle if its success probability >= 0.65, else intercept()."""
    prob, tdir = tackle_choice(ctx, i)
    c = select((prob >= 0.65) & ~ctx.kickable[i], cmd_tackle(tdir, True), intercept(ctx, i))
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def _circumcentre(a, b, c):
    d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ok = jnp.abs(d) > 1e-6
    d = jnp.where(ok, d, 1.0)
    a2, b2, c2 = jnp.sum(a * a), jnp.sum(b * b), jnp.sum(c * c)
    ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d
    uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d
    return jnp.stack([ux, uy]), ok


def defend_goal_thesis(ctx, i):
    """Seed 001's DEFEND_GOAL: go to the circumcentre of (own goalie, the goal post farther from
    the goalie, ball); the formation position instead when that point is > 10 m from it, our side
    reaches the ball first, the ball is at x' < -34, or a teammate is faster or closer to the ball."""
    fr, p, v, body = own_state(ctx, i)
    dt = p.dtype
    P = ctx.num_players
    idx = jnp.arange(P)
    mates = (ctx.side == ctx.side[i]) & (idx != i) & ctx.world.enabled
    gk = mates & ctx.goalie
    has_gk = jnp.any(gk)
    gpos = jnp.where(has_gk, fr.pos[jnp.argmax(gk)], jnp.asarray([-GOAL_X, 0.0], dt))
    post_a = jnp.asarray([-GOAL_X, GOAL_HW], dt)
    post_b = jnp.asarray([-GOAL_X, -GOAL_HW], dt)
    far = jnp.where(safe_norm(post_a - gpos) >= safe_norm(post_b - gpos), post_a, post_b)
    cc, cc_ok = _circumcentre(gpos, far, fr.ball_pos)
    home_w, _ = home_and_power(ctx, i)
    home = home_w * fr.sign
    self_min, mate_min, opp_min = team_reach(ctx, i)
    closer = jnp.any(mates & ~ctx.goalie & (ctx.ball_dist < ctx.ball_dist[i]))
    fallback = (
        (~cc_ok) | (safe_norm(cc - home) > 10.0) | (jnp.minimum(self_min, mate_min) < opp_min) | (fr.ball_pos[0] < -34.0) | (mate_min < self_min) | closer
    )
    tgt = jnp.where(fallback, home, cc)
    c = go_to(ctx, i, tgt, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def block(ctx, i):
    """Seed 001's BLOCK (Marlik block): intercept if we reach the ball first or within one cycle
    of the opponents; else tackle if its probability >= 0.85; else stand on the line from the
    dribbler (the opponent nearest the ball) towards its predicted target (-52.5, 0.95 y), or the
    goal centre within 20 m, half-way between (1.5 .. 8 m ahead of the dribbler), turned sideways
    to the ball when there."""
    fr, p, v, body = own_state(ctx, i)
    dt = p.dtype
    P = ctx.num_players
    opps = (ctx.side != ctx.side[i]) & ctx.world.enabled
    self_min, mate_min, opp_min = team_reach(ctx, i)
    first = self_min <= opp_min + 1
    prob, tdir = tackle_choice(ctx, i)
    do_tackle = (prob >= 0.85) & ~ctx.kickable[i]
    dd = jnp.where(opps, safe_norm(fr.pos - fr.ball_pos), jnp.inf)
    k = jnp.argmin(dd)
    drib = fr.pos[k]
    close = safe_norm(drib - jnp.asarray([-GOAL_X, 0.0], dt)) < 20.0
    goal_t = jnp.where(close, jnp.asarray([-GOAL_X, 0.0], dt), jnp.stack([jnp.asarray(-GOAL_X, dt), 0.95 * drib[1]]))
    u = safe_unit(goal_t - drib)
    ahead = jnp.clip(0.5 * safe_norm(p - drib), 1.5, jnp.minimum(8.0, safe_norm(goal_t - drib)))
    tgt = drib + u * ahead
    g = go_to(ctx, i, tgt, 0.5, ctx.pp.max_dash_power)
    ba = vec_angle(fr.ball_pos - p)
    side_a = wrap_angle(ba + jnp.pi / 2.0)
    side_b = wrap_angle(ba - jnp.pi / 2.0)
    want = jnp.where(jnp.abs(wrap_angle(side_a - body)) <= jnp.abs(wrap_angle(side_b - body)), side_a, side_b)
    rel = wrap_angle(want - body)
    sideways = turn_cmd(ctx, i, rel, jnp.abs(rel) >= deg2rad(1.0))
    stand = select(g.ok, g, sideways)
    c = first_of([(first & ~ctx.kickable[i], intercept(ctx, i)), (do_tackle, cmd_tackle(tdir, True))], stand)
    del P
    return with_ok(c, c.ok | ctx.world.coll_post[i])
