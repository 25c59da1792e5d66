"""Shooting (hfo.md 4.3): the shot planner over goal targets and speeds, and SHOOT."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from jaxsoccer.behaviours.context import GOAL_HW, GOAL_X, N_PATH, SHOT_BUFFER, SHOT_SPEEDS, SHOT_TARGETS, kin_of, team_sets
from jaxsoccer.behaviours.evaluation import ray_reach
from jaxsoccer.behaviours.kicking import kick_rate, max_speed_along, smart_kick_info
from jaxsoccer.sim.vecmath import rad2deg, safe_norm, safe_unit, vec_angle, wrap_angle

# ------------------------------------------------------------------------------------ shooting


@struct.dataclass
class ShotPlan:
    found: jax.Array  # () a safe course exists
    target: jax.Array  # (2,) own frame
    speed: jax.Array  # () first ball speed
    score: jax.Array
    one_kick: jax.Array
    dist: jax.Array  # () ball to goal centre


def shot_plan(ctx, i, side=None) -> ShotPlan:
    """Spec 4.3 SHOOT's course generator for player i (dense: 25 targets x 6 speeds x N_PATH steps
    x opponents). For each target the smallest safe first speed, scored; the best course."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b, vb = fr.ball_pos, fr.ball_vel
    _, _, oi, ov = team_sets(ctx, i, side)
    kin = kin_of(ctx, fr, oi)
    og = ctx.goalie[oi] & ov
    top = jnp.asarray([GOAL_X, -GOAL_HW], dt)
    bot = jnp.asarray([GOAL_X, GOAL_HW], dt)
    dl = jnp.minimum(1.5, 0.6 + 0.042 * safe_norm(b - top))
    dr = jnp.minimum(1.5, 0.6 + 0.042 * safe_norm(b - bot))
    t = jnp.linspace(0.0, 1.0, SHOT_TARGETS).astype(dt)
    ys = (-GOAL_HW + dl) + t * ((GOAL_HW - dr) - (-GOAL_HW + dl))
    tg = jnp.stack([jnp.full_like(ys, GOAL_X), ys], -1)  # (25, 2)
    rel = tg - b
    D = safe_norm(rel)
    u = safe_unit(rel)
    _, amax = kick_rate(ctx, i, fr)
    smax = jnp.asarray(pp.ball_speed_max, dt)
    s1 = max_speed_along(vb, u, amax, smax)  # one-kick maximum speed per target
    s0 = jnp.maximum(jnp.maximum((D + 5.0) * (1.0 - pp.ball_decay), s1), 1.5)
    speeds = s0[:, None] + 0.3 * jnp.arange(SHOT_SPEEDS, dtype=dt)[None, :]  # (25, 6)
    sp_ok = speeds <= smax + 1e-3
    speeds = jnp.minimum(speeds, smax)
    frac = D[:, None] * (1.0 - pp.ball_decay) / speeds
    crosses = frac < 1.0
    n_cross = jnp.ceil(jnp.log(jnp.maximum(1.0 - frac, 1e-6)) / jnp.log(pp.ball_decay))
    crosses = crosses & (n_cross <= N_PATH)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    travel = speeds[..., None] * (1.0 - pp.ball_decay**n) / (1.0 - pp.ball_decay)  # (25, 6, N)
    mask = n[None, None, :] <= n_cross[..., None]
    kr = ctx.kick_area[oi]
    cr = pp.catchable_area_l
    ((g_reach, f_reach),) = ray_reach(kin, ov, og, b, u, travel, n, mask, kr, cr, SHOT_BUFFER)
    safe = sp_ok & crosses & ~g_reach & ~f_reach  # (25, 6)
    found_t = jnp.any(safe, 1)
    k = jnp.argmax(safe, 1)
    ar = jnp.arange(SHOT_TARGETS)
    spd = speeds[ar, k]
    # "never reaches" (one cycle more for the opponents) matters only at each target's chosen
    # speed: tested on those 25 courses alone, not on all 25 x 6
    ((g_reach1, f_reach1),) = ray_reach(kin, ov, og, b, u, travel[ar, k][:, None], n, mask[ar, k][:, None], kr, cr, SHOT_BUFFER, extras=(1.0,))
    g_never = ~g_reach1[:, 0]
    o_never = ~f_reach1[:, 0]
    one_kick = spd <= s1 + 1e-6
    has_g = jnp.any(og)
    gpos = jnp.sum(jnp.where(og[:, None], fr.pos[oi], 0.0), 0)
    gdir = vec_angle(gpos - b)
    delta = rad2deg(jnp.abs(wrap_angle(vec_angle(rel) - gdir)))
    sigma = jnp.where(g_never, 1.0, 10.0)
    g_rate = jnp.where(has_g, 1.0 - jnp.exp(-(delta**2) / (2.0 * sigma**2)), 1.0)
    y_rate = jnp.where(D > 8.0, jnp.exp(-(jnp.maximum(0.0, jnp.abs(ys) - 4.0) ** 2) / (2.0 * 5.51**2)), 1.0)
    score = (1.0 + 50.0 * one_kick + 100.0 * g_never + 100.0 * o_never) * g_rate * y_rate
    score = jnp.where(found_t, score, -1.0)
    j = jnp.argmax(score)
    return ShotPlan(
        found=jnp.any(found_t), target=tg[j], speed=spd[j], score=score[j], one_kick=one_kick[j], dist=safe_norm(b - jnp.asarray([GOAL_X, 0.0], dt))
    )


def _open_goal_point(ctx, i, side=None):
    """The goal-line point (own frame) at the centre of the largest open angle (HFO's blockers)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    b = fr.ball_pos
    _, _, oi, ov = team_sets(ctx, i, side)
    a_lo = jnp.arctan2(-GOAL_HW - b[1], GOAL_X - b[0])
    a_hi = jnp.arctan2(GOAL_HW - b[1], GOAL_X - b[0])
    rel = fr.pos[oi] - b
    d = safe_norm(rel)
    phi = vec_angle(rel)
    w = jnp.arctan2(0.5425, d)
    lo, hi = phi - w, phi + w
    starts = jnp.concatenate([a_lo[None], hi])
    cand = jnp.concatenate([jnp.ones((1,), bool), ov])
    inside = ov[None, :] & (lo[None, :] < starts[:, None]) & (starts[:, None] < hi[None, :])
    valid = cand & (starts >= a_lo) & ~jnp.any(inside, 1)
    end = jnp.minimum(a_hi, jnp.min(jnp.where(ov[None, :] & (lo[None, :] >= starts[:, None]), lo[None, :], jnp.inf), 1))
    length = jnp.where(valid, end - starts, -jnp.inf)
    k = jnp.argmax(length)
    centre = jnp.where(length[k] > 0, starts[k] + 0.5 * length[k], 0.5 * (a_lo + a_hi))
    y = b[1] + jnp.tan(centre) * (GOAL_X - b[0])
    return jnp.stack([jnp.asarray(GOAL_X, dt), jnp.clip(y, -GOAL_HW, GOAL_HW)])


def shoot(ctx, i, side=None):
    """SHOOT (spec 4.3): smart_kick(best course, speed, 0.99 speed, 3); without a safe course kick
    at full speed to the centre of the largest goal opening. ok False when not kickable or the
    kick planner cannot reach 99 % of the speed."""
    return shoot_info(ctx, i, side)[0]


def shoot_with_plan(ctx, i, plan: ShotPlan):
    return shoot_with_plan_info(ctx, i, plan)[0]


def kick_intent(two, target_world, speed):
    """(3,) [speed, x, y] of a pending second kick (speed 0: none), the scripted players' memory."""
    return jnp.concatenate([jnp.where(two, speed, 0.0)[None], jnp.asarray(target_world)])


def shoot_with_plan_info(ctx, i, plan: ShotPlan):
    """(command, intent) of the shot along ``plan`` (see :func:`kick_intent`)."""
    fr = ctx.frame(i)
    tw = plan.target * fr.sign
    cmd, two = smart_kick_info(ctx, i, tw, plan.speed, 0.99 * plan.speed, 3)
    return cmd, kick_intent(two, tw, plan.speed)


def shoot_info(ctx, i, side=None):
    """(command, intent) of SHOOT (see :func:`shoot`)."""
    fr = ctx.frame(i)
    plan = shot_plan(ctx, i, side)
    tgt = jnp.where(plan.found, plan.target, _open_goal_point(ctx, i, side))
    spd = jnp.where(plan.found, plan.speed, ctx.pp.ball_speed_max)
    cmd, two = smart_kick_info(ctx, i, tgt * fr.sign, spd, 0.99 * spd, 3)
    return cmd, kick_intent(two, tgt * fr.sign, spd)
