"""Holding the ball (hfo.md 4.3, librcsc ``Body_HoldBall2008``): what the agent's DRIBBLE does when
no dribble improves the field evaluation. In order: turn towards the face point when the ball
stays safely kickable next cycle; else keep the ball just in front of the body; else kick it to
the best keep point around the body (farthest from the opponents' control); else stop it."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import cmd_none, first_of, own_state, select, team_sets
from jaxsoccer.behaviours.kicking import kick_accel_cmd, kick_rate
from jaxsoccer.behaviours.movement import turn_to_point
from jaxsoccer.physics import per_player
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import deg2rad, polar, safe_norm, vec_angle, wrap_angle

KEEP_SCORE = 100.0  # a keep point no opponent threatens
KEEP_DIRS = 20
KEEP_RINGS = (0.4, 0.6, 0.8)  # keep point radii: player + ball size + kickable margin x these
PITCH_MARGIN = 0.2
FACE_POINT_X = field.HALF_LENGTH - 5.0  # Body_HoldBall's default face point (47.5, 0)


def _per_player(ctx, x, i):
    return jnp.broadcast_to(jnp.asarray(x), (ctx.num_players,))[i]


def _in_pitch(pts):
    return (jnp.abs(pts[..., 0]) < field.HALF_LENGTH - PITCH_MARGIN) & (jnp.abs(pts[..., 1]) < field.HALF_WIDTH - PITCH_MARGIN)


def keep_point_score(ctx, i, pts, side=None):
    """Body_HoldBall's ``evaluateKeepPoint`` of keep points ``pts`` (..., 2, own frame). From 100,
    for every opponent within tackle distance + 2 m of the ball (not tackling), with its next
    position q and its body direction: -100 / -50 / -25 when q is within half its control area /
    its control area + 0.1 / the tackle distance - 0.2 of the point (control area: the catchable
    area for a goalie with q and the point in its penalty area, else the kickable area); -20 / -10
    when the point is within 0.8 x / 1 x the control area of its body line; -30 when its tackle
    there would succeed with probability > 0.7; -20 when one dash in front of it would make the
    point kickable, else -10 when one dash would bring it within tackle reach. Then scaled down
    for points far from the player's next position (more than kickable_area - 0.4) when the ball
    would move more than 1.6 kickable areas."""
    fr, p, v, _ = own_state(ctx, i)
    pp = ctx.pp
    _, _, oi, ov = team_sets(ctx, i, side)
    opp_next = fr.pos[oi] + fr.vel[oi]  # (O, 2)
    consider = (
        ov & (safe_norm(fr.pos[oi] - fr.ball_pos) <= pp.tackle_dist + _per_player(ctx, pp.player_speed_max, i) + 1.0) & (ctx.world.tackle_cycles[oi] == 0)
    )
    in_pa = lambda q: (q[..., 0] > field.HALF_LENGTH - field.PENALTY_AREA_LENGTH) & (jnp.abs(q[..., 1]) < field.PENALTY_AREA_HALF_WIDTH)
    goalie_area = ctx.goalie[oi] & in_pa(opp_next)
    pt = pts[..., None, :]
    ctrl = jnp.where(goalie_area & in_pa(pt), pp.catchable_area_l, ctx.kick_area[oi])  # (..., O)
    rel = pt - opp_next
    d = safe_norm(rel)
    pen = jnp.where(d < 0.5 * ctrl, 100.0, jnp.where(d < ctrl + 0.1, 50.0, jnp.where(d < pp.tackle_dist - 0.2, 25.0, 0.0)))
    # the opponent's own frame (x along its body): body line, tackle and next-cycle reach
    ob = fr.body[oi]
    c, s_ = jnp.cos(ob), jnp.sin(ob)
    x2 = rel[..., 0] * c + rel[..., 1] * s_
    y2 = -rel[..., 0] * s_ + rel[..., 1] * c
    line = jnp.abs(y2)
    pen = pen + jnp.where(line < 0.8 * ctrl, 20.0, jnp.where(line < ctrl, 10.0, 0.0))
    td = jnp.where(x2 > 0.0, pp.tackle_dist, pp.tackle_back_dist)
    fail = (jnp.abs(x2) / jnp.maximum(td, 1e-5)) ** pp.tackle_exponent + (jnp.abs(y2) / pp.tackle_width) ** pp.tackle_exponent
    pen = pen + jnp.where((td > 1e-5) & (fail < 0.3), 30.0, 0.0)
    max_accel = pp.max_dash_power * per_player(pp.dash_power_rate, ctx.num_players, p.dtype)[oi] * per_player(pp.effort_max, ctx.num_players, p.dtype)[oi]
    ahead = x2 > 0.0
    next_kick = (jnp.abs(y2) < ctrl) & ahead & ((jnp.abs(x2) < max_accel) | (safe_norm(jnp.stack([x2 - max_accel, y2], -1)) < ctrl + 0.1))
    next_tackle = (jnp.abs(y2) < 0.7 * pp.tackle_width) & ahead & (x2 - max_accel < pp.tackle_dist - 0.25)
    pen = pen + jnp.where(next_kick, 20.0, jnp.where(next_tackle, 10.0, 0.0))
    score = KEEP_SCORE - jnp.sum(jnp.where(consider, pen, 0.0), -1)
    far_move = safe_norm(pts - fr.ball_pos) > 1.6 * ctx.kick_area[i]
    thr = ctx.kick_area[i] - 0.4
    rate = 1.0 - 0.5 * jnp.maximum(0.0, (safe_norm(pts - (p + v)) - thr) / 0.4)
    return jnp.where(far_move, score * rate, score)


def _keep_points(ctx, i, rate):
    """(points (K, 2), feasible (K,), kick rate there (K,)): Body_HoldBall's candidates around the
    next position, 20 directions x the near / mid / far rings: reachable with one kick, stoppable
    there, and (mid and far) safe from the noise of the kick (its kick_rand scaled by the power
    and the current ball position and speed, as ``createKeepPoints`` does)."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    ang = jnp.asarray(np.deg2rad(np.arange(KEEP_DIRS) * 360.0 / KEEP_DIRS - 180.0), dt)
    ring = jnp.asarray(KEEP_RINGS, dt)
    rad = ctx.psize[i] + pp.ball_size + ctx.kmargin[i] * ring  # (3,)
    R, A = jnp.meshgrid(rad, ang, indexing="ij")
    R, A = R.reshape(-1), A.reshape(-1)
    pts = (p + v) + polar(R, A)  # (K, 2)
    move = pts - fr.ball_pos
    accel = move - fr.ball_vel
    can_kick = safe_norm(accel) < pp.maxpower * rate
    dir_diff = jnp.abs(wrap_angle(A - body))
    rate_there = ctx.kpr[i] * (1.0 - 0.25 * dir_diff / jnp.pi - 0.25 * (R - ctx.psize[i] - pp.ball_size) / ctx.kmargin[i])
    can_stop = safe_norm(move) * pp.ball_decay < pp.maxpower * rate_there
    rb = fr.ball_pos - p
    cur_dir = jnp.abs(wrap_angle(vec_angle(rb) - body)) / jnp.pi
    cur_dist = (safe_norm(rb) - ctx.psize[i] - pp.ball_size) / ctx.kmargin[i]
    pos_rate = 0.5 + 0.25 * (cur_dir + cur_dist)
    speed_rate = 0.5 + 0.5 * safe_norm(fr.ball_vel) / (pp.ball_speed_max * pp.ball_decay)
    kick_power = safe_norm(accel) / jnp.maximum(rate, 1e-9)
    kick_noise = _per_player(ctx, pp.kick_rand, i) * (kick_power / pp.maxpower) * (pos_rate + speed_rate)
    noise = (safe_norm(v) * pp.player_rand + safe_norm(move) * pp.ball_rand + kick_noise) * 0.95
    quiet = (R == rad[0]) | (noise < ctx.kick_area[i] - R - 0.1)
    return pts, _in_pitch(pts) & can_kick & can_stop & quiet, rate_there


def hold_ball(ctx, i, face_point_own=None, side=None):
    """Body_HoldBall (see the module docstring); ``ok`` True whenever the ball is kickable (HFO's
    DRIBBLE counts the hold as done), no command otherwise. ``face_point_own``: the turn target
    (own frame; default (47.5, 0))."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    face = jnp.asarray([FACE_POINT_X, 0.0], dt) if face_point_own is None else jnp.asarray(face_point_own, dt)
    my_next = p + v
    ball_next = fr.ball_pos + fr.ball_vel
    rate, _ = kick_rate(ctx, i, fr)
    # the keep points' scores at once: the ball's next position (1), the point in front (2), the
    # keep points around the body (3)
    front = my_next + polar(ctx.psize[i] + pp.ball_size + 0.05, body)
    pts, feasible, rate_there = _keep_points(ctx, i, rate)
    scores = keep_point_score(ctx, i, jnp.concatenate([ball_next[None], front[None], pts]), side)
    # 1. turn towards the face point while the ball stays safely kickable
    safe = ctx.kick_area[i] - safe_norm(v) * pp.player_rand - safe_norm(fr.ball_vel) * pp.ball_rand - 0.15
    inertia_end = p + v / (1.0 - ctx.decay[i])
    facing = jnp.abs(wrap_angle(vec_angle(face - inertia_end) - body)) < deg2rad(5.0)
    turn_ok = _in_pitch(ball_next) & (safe_norm(ball_next - my_next) <= safe) & ~facing & (scores[0] >= KEEP_SCORE)
    # 2. keep the ball just in front of the body
    a_front = front - fr.ball_pos - fr.ball_vel
    front_ok = _in_pitch(front) & (safe_norm(a_front) <= pp.maxpower * rate) & (scores[1] >= KEEP_SCORE)
    # 3. the best keep point around the body
    raw = scores[2:]
    # evaluateKeepPoints' tie-break: safe points by their kick rate, the others by the ball's move
    score = jnp.where(feasible, raw + jnp.where(raw < KEEP_SCORE, safe_norm(pts - fr.ball_pos), 1000.0 * rate_there), -jnp.inf)
    k = jnp.argmax(score)
    a_keep = pts[k] - fr.ball_pos - fr.ball_vel
    # 4. stop the ball; one kick command for whichever of 2-4 applies
    accel = jnp.where(front_ok, a_front, jnp.where(feasible[k], a_keep, -fr.ball_vel))
    out = select(turn_ok, turn_to_point(ctx, i, face, True), kick_accel_cmd(ctx, i, accel, True, fr))
    return first_of([(~ctx.kickable[i], cmd_none(False, dt))], out)
