"""Dribbling (hfo.md 4.3): the short-dribble and self-pass searches, DRIBBLE_TO, and the hard kick
at goal of the scripted players' preprocess. The agent's DRIBBLE is ``agent_dribble``."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer.behaviours.context import (
    GOAL_X,
    HFO_KICK_BUFFER,
    N_PATH,
    cmd_none,
    dash_dist,
    first_of,
    kin_of,
    own_state,
    reach_ok,
    select,
    team_sets,
)
from jaxsoccer.behaviours.evaluation import field_eval, in_play_area, in_play_area_xy, ray_reach
from jaxsoccer.behaviours.kicking import kick_accel_cmd, kick_rate, smart_kick
from jaxsoccer.behaviours.movement import intercept
from jaxsoccer.sim.vecmath import deg2rad, norm_xy, polar, safe_norm, safe_unit, vec_angle, wrap_angle

# ------------------------------------------------------------------------------------ dribbling

DRIBBLE_DIRS = 16
DRIBBLE_DASHES = (2, 3, 4)
DRIBBLE_FRONT = 0.6  # the ball ends this far in front of the player after the dashes (m)
T_DRIBBLE = 1 + 2 + 5
TRAP_MAX_X = 51.5  # ShortDribbleGenerator rejects trap points beyond |x| > 51.5


@struct.dataclass
class DribbleSet:
    valid: jax.Array  # (C,)
    accel: jax.Array  # (C, 2) own-frame kick acceleration
    end: jax.Array  # (C, 2) ball position after the plan
    value: jax.Array  # (C,)
    direction: jax.Array  # (C,) movement direction (rad, own frame)
    turns: jax.Array  # (C,) turns after the kick
    dashes: jax.Array  # (C,) dashes after the turns


def _dribble_plans(ctx, i, fr, dirs, n_dash, side=None, check_opponents=True):
    """Kick + 0-2 turns + n_dash dashes along ``dirs`` (own-frame radians, (C,)), the kick chosen so
    that the ball ends DRIBBLE_FRONT m in front of the player after the dashes. Returns
    (valid, accel, end, move_dir, T)."""
    pp = ctx.pp
    dt = fr.pos.dtype
    p, v, body = fr.pos[i], fr.vel[i], fr.body[i]
    b, vb = fr.ball_pos, fr.ball_vel
    d = ctx.decay[i]
    alpha = jnp.abs(wrap_angle(dirs - body))
    no_turn = alpha <= deg2rad(11.25)
    move_dir = jnp.where(no_turn, body, dirs)
    speed1 = safe_norm(v) * d  # speed at the first turn (after the kick cycle)
    mt1 = jnp.pi / (1.0 + ctx.inertia[i] * speed1)
    mt2 = mt1 + jnp.pi / (1.0 + ctx.inertia[i] * speed1 * d)
    n_turn = jnp.where(no_turn, 0, jnp.where(alpha <= mt1, 1, 2)).astype(dt)
    turn_ok = no_turn | (alpha <= mt2)  # at most two turns
    nd = jnp.asarray(n_dash, dt)
    T = 1.0 + n_turn + nd
    um = polar(jnp.ones_like(move_dir), move_dir)
    t = jnp.arange(1, T_DRIBBLE + 1, dtype=dt)  # (Tm,)
    drift = p + v * ((1.0 - d**t) / (1.0 - d))[:, None]  # (Tm, 2)
    dash_n = jnp.clip(t[None, :] - 1.0 - n_turn[:, None], 0.0, nd[:, None])  # (C, Tm)
    dd = dash_dist(ctx.acc[i], d, dash_n)
    # the (C, Tm) paths with x / y apart (no minor axis of 2 under vmap; golden rollouts unchanged)
    ppx, ppy = drift[None, :, 0] + um[:, 0:1] * dd, drift[None, :, 1] + um[:, 1:2] * dd
    pT = p + v * ((1.0 - d**T) / (1.0 - d))[:, None] + um * dash_dist(ctx.acc[i], d, nd)[:, None]
    target = pT + um * DRIBBLE_FRONT
    fT = (1.0 - pp.ball_decay**T) / (1.0 - pp.ball_decay)
    V = (target - b) / fT[:, None]
    a = V - vb
    _, amax = kick_rate(ctx, i, fr)
    kick_ok = (safe_norm(a) <= amax) & (safe_norm(V) <= pp.ball_speed_max * 0.999)
    gb = ((1.0 - pp.ball_decay**t) / (1.0 - pp.ball_decay))[None, :]
    bpx, bpy = b[0] + V[:, 0:1] * gb, b[1] + V[:, 1:2] * gb  # (C, Tm)
    live = t[None, :] <= T[:, None]
    sep = norm_xy(bpx - ppx, bpy - ppy)
    no_coll = jnp.all(~live | (sep > ctx.psize[i] + pp.ball_size + 0.05), -1)
    in_area = jnp.all(~live | in_play_area_xy(bpx, bpy, fr.sign, 0.5), -1)
    valid = kick_ok & no_coll & in_area & ctx.kickable[i] & turn_ok
    if check_opponents:
        _, _, oi, ov = team_sets(ctx, i, side)
        kin = kin_of(ctx, fr, oi)
        og = ctx.goalie[oi] & ov
        gT = ((1.0 - pp.ball_decay**t) / (1.0 - pp.ball_decay))[None, :]
        ((g_r, f_r),) = ray_reach(
            kin, ov, og, b, safe_unit(V), (safe_norm(V)[:, None] * gT)[:, None, :], t, live[:, None, :], ctx.kick_area[oi], pp.catchable_area_l, 0.0
        )
        valid = valid & ~g_r[:, 0] & ~f_r[:, 0]
    return valid, a, target, move_dir, T


def dribble_search(ctx, i, side=None) -> DribbleSet:
    """Spec 4.3 short dribble: 16 directions x 2-4 dashes; reject plans an opponent reaches first,
    that leave the pitch (0.5 m margin) or whose trap point lies beyond |x| > 51.5; value = E of the
    end state with the agent as holder."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    dirs = jnp.asarray(np.deg2rad(np.arange(DRIBBLE_DIRS) * 360.0 / DRIBBLE_DIRS - 180.0), dt)
    dd = jnp.repeat(dirs, len(DRIBBLE_DASHES))
    nd = jnp.tile(jnp.asarray(DRIBBLE_DASHES, dt), DRIBBLE_DIRS)
    valid, a, end, mdir, T = _dribble_plans(ctx, i, fr, dd, nd, side)
    valid = valid & (jnp.abs(end[:, 0]) <= TRAP_MAX_X)
    _, _, oi, ov = team_sets(ctx, i, side)
    value, _ = field_eval(end, fr.pos[oi], ov, ctx.goalie[oi] & ov, jnp.ones(end.shape[:1], bool))
    return DribbleSet(valid=valid, accel=a, end=end, value=jnp.where(valid, value, -jnp.inf), direction=mdir, turns=T - 1.0 - nd, dashes=nd)


_SP_DIRS = np.deg2rad(np.arange(-80.0, 81.0, 20.0))
_SP_DIST = np.array([6.0, 10.0, 14.0])


@struct.dataclass
class SelfPassSet:
    valid: jax.Array  # (C,)
    accel: jax.Array  # (C, 2)
    point: jax.Array  # (C, 2)
    value: jax.Array  # (C,)


def self_pass_search(ctx, i, side=None) -> SelfPassSet:
    """Self passes (long dribble into space, spec 7.1): kick the ball 6 / 10 / 14 m towards 9
    directions within +-80 deg of the attack direction so that it arrives when the player does
    (its reach, one cycle lost to the kick); safe when no opponent reaches the path before that."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b, vb = fr.ball_pos, fr.ball_vel
    ang = jnp.asarray(np.repeat(_SP_DIRS, len(_SP_DIST)), dt)
    L = jnp.asarray(np.tile(_SP_DIST, len(_SP_DIRS)), dt)
    u = polar(jnp.ones_like(ang), ang)
    pt = b + u * L[:, None]  # (C, 2)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    kin = kin_of(ctx, fr, jnp.reshape(jnp.asarray(i, jnp.int32), (1,)))
    rr = ctx.kick_area[i] - HFO_KICK_BUFFER - 0.2
    ok = reach_ok(kin, pt[:, None, None, :], n[None, :, None], rr, -1.0)[..., 0]  # (C, N)
    ns = jnp.where(jnp.any(ok, 1), jnp.argmax(ok, 1) + 1.0, jnp.inf).astype(dt)
    fn = (1.0 - pp.ball_decay ** jnp.minimum(ns, N_PATH)) / (1.0 - pp.ball_decay)
    V = u * (L / fn)[:, None]
    a = V - vb
    _, amax = kick_rate(ctx, i, fr)
    kick_ok = (safe_norm(a) <= amax) & (safe_norm(V) <= pp.ball_speed_max * 0.999) & jnp.isfinite(ns)
    travel = safe_norm(V)[:, None] * (1.0 - pp.ball_decay**n) / (1.0 - pp.ball_decay)
    travel = jnp.minimum(travel, L[:, None])  # (C, N)
    mask = n[None, :] <= ns[:, None]
    _, _, oi, ov = team_sets(ctx, i, side)
    okin = kin_of(ctx, fr, oi)
    og = ctx.goalie[oi] & ov
    ((g_r, f_r),) = ray_reach(okin, ov, og, b, u, travel[:, None, :], n, mask[:, None, :], ctx.kick_area[oi], pp.catchable_area_l, 0.2)
    g_r, f_r = g_r[:, 0], f_r[:, 0]
    # the ball must not run into the kicker in the first cycles
    p, v = fr.pos[i], fr.vel[i]
    d = ctx.decay[i]
    t3 = jnp.arange(1, 3, dtype=dt)
    drift = p + v * ((1.0 - d**t3) / (1.0 - d))[:, None]
    b3 = b + V[:, None, :] * ((1.0 - pp.ball_decay**t3) / (1.0 - pp.ball_decay))[None, :, None]
    no_coll = jnp.all(safe_norm(b3 - drift[None]) > ctx.psize[i] + pp.ball_size + 0.05, -1)
    valid = kick_ok & ~g_r & ~f_r & in_play_area(pt, fr.sign, 1.0) & no_coll & ctx.kickable[i]
    value, _ = field_eval(pt, fr.pos[oi], ov, og, jnp.ones(pt.shape[:1], bool))
    return SelfPassSet(valid=valid, accel=a, point=pt, value=jnp.where(valid, value, -jnp.inf))


def keep_in_front(ctx, i, ok=False):
    """Keep the ball: kick it to a spot 0.6 m in front of the player's next position (where
    reachable), else stop it (DRIBBLE_TO at its target, and when no dribble kick is feasible)."""
    fr, p, v, body = own_state(ctx, i)
    b, vb = fr.ball_pos, fr.ball_vel
    spot = p + v + polar(jnp.asarray(0.6, p.dtype), body)
    a = spot - b - vb
    _, amax = kick_rate(ctx, i, fr)
    a = jnp.where(safe_norm(a) <= amax, a, -vb)
    return select(ctx.kickable[i], kick_accel_cmd(ctx, i, a, ok, fr), cmd_none(False, p.dtype))


def dribble_to(ctx, i, target_own, thr=1.0, power=100.0, dashes=2):
    """Spec 4.1 dribble_to: kick the ball along the direction to ``target_own`` so that it stays
    within reach after the turns and ``dashes`` dashes (fewer dashes if that is not feasible); fetch
    it first (intercept) when not kickable; hold it when the ball is within ``thr`` of the target.
    ok True when a kick or the fetch produced a command."""
    fr, p, v, body = own_state(ctx, i)
    dt = p.dtype
    dirv = vec_angle(target_own - fr.ball_pos)
    nds = jnp.asarray([float(dashes), max(1.0, dashes - 1.0), 1.0], dt)
    valid, a, _, _, _ = _dribble_plans(ctx, i, fr, jnp.full((3,), dirv, dt), nds, check_opponents=False)
    k = jnp.argmax(valid)
    kick = kick_accel_cmd(ctx, i, a[k], True, fr)
    arrived = safe_norm(target_own - fr.ball_pos) <= thr
    kick_branch = first_of([(arrived, keep_in_front(ctx, i, False)), (valid[k], kick)], keep_in_front(ctx, i, False))
    return select(ctx.kickable[i], kick_branch, intercept(ctx, i))


def opponent_kickable(ctx, i):
    """Some opponent of i has the ball within its (server) kickable area."""
    opp = (ctx.side != ctx.side[i]) & ctx.world.enabled
    return jnp.any(opp & ctx.srv_kickable)


def hard_kick_at_goal(ctx, i):
    """Spec 4.3 DRIBBLE preprocess / 7.1 step 3: with an opponent also kicking, kick hard towards
    the goal centre, or to (45, 0) from a wide position (x > 36, |y| > 10)."""
    fr = ctx.frame(i)
    b = fr.ball_pos
    wide = (b[0] > 36.0) & (jnp.abs(b[1]) > 10.0)
    tgt = jnp.where(wide, jnp.asarray([45.0, 0.0], b.dtype), jnp.asarray([GOAL_X, 0.0], b.dtype))
    return smart_kick(ctx, i, tgt * fr.sign, ctx.pp.ball_speed_max, 0.5 * ctx.pp.ball_speed_max, 1)
