"""Kick planning: the kick rate, kicks that produce a wanted ball acceleration, and ``smart_kick``
(one kick, else a two-kick plan through intermediate spots in the kickable area)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import cmd_kick, cmd_none, first_of, own_state, select, with_ok
from jaxsoccer.sim.vecmath import polar, rad2deg, safe_norm, safe_unit, vec_angle, wrap_angle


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


# 2-kick plan: intermediate ball spots in the kicker's body frame at the next cycle
_R2 = np.array([0.5, 0.7, 0.9])
_A2 = np.deg2rad(np.arange(8) * 45.0 - 180.0)
_SPOTS = np.stack(np.meshgrid(_R2, _A2, indexing="ij"), -1).reshape(-1, 2)  # (24, 2) radius, angle


def smart_kick(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """Spec 4.1 smart_kick (see :func:`smart_kick_info`)."""
    return smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks)[0]


def smart_kick_info(ctx, i, target_world, speed, speed_thr, max_kicks=3):
    """(command, two_kick) of spec 4.1 smart_kick towards ``target_world`` (world frame, m) with first speed ``speed``
    (m/cycle, capped at ball_speed_max), successful if at least ``speed_thr`` is reached within
    ``max_kicks`` kicks. One kick when it suffices (its own maximum counts if >= speed_thr), else
    the first kick of the best two-kick plan; otherwise the best preparatory kick with ok False.
    No command (ok False) when the ball is not kickable (HFO's 1.03 m test). ``two_kick`` says
    the command is the first of a two-kick plan (callers that keep intentions, like the scripted
    players, then execute the second kick next cycle without re-planning)."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    tgt = target_world * fr.sign
    b, vb = fr.ball_pos, fr.ball_vel
    u = safe_unit(tgt - b)
    smax = jnp.asarray(pp.ball_speed_max, b.dtype)
    speed = jnp.minimum(jnp.asarray(speed, b.dtype), smax)
    rate, amax = kick_rate(ctx, i, fr)
    s1 = max_speed_along(vb, u, amax, smax)
    one_ok = s1 >= speed_thr
    a1 = jnp.minimum(speed, s1) * u - vb
    # two kicks: first kick puts the ball at spot c (after the step), second kick from there
    p1 = p + v
    rad, ang = jnp.asarray(_SPOTS[:, 0], b.dtype), jnp.asarray(_SPOTS[:, 1], b.dtype)
    c = p1 + polar(rad, body + ang)  # (24, 2)
    a_first = c - b - vb
    first_ok = safe_norm(a_first) <= amax
    w1 = (c - b) * pp.ball_decay
    rate2 = ctx.kpr[i] * (1.0 - 0.25 * jnp.abs(ang) / jnp.pi - 0.25 * (rad - ctx.psize[i] - pp.ball_size) / ctx.kmargin[i])
    amax2 = jnp.minimum(pp.maxpower * rate2, pp.ball_accel_max)
    s2 = max_speed_along(w1, u, amax2, smax)
    s2 = jnp.where(first_ok & (safe_norm(c - b) <= smax), s2, 0.0)
    score2 = jnp.minimum(s2, speed) - 0.01 * safe_norm(a_first)
    g = jnp.argmax(score2)
    two_ok = (max_kicks >= 2) & (s2[g] >= speed_thr)
    kickable = ctx.kickable[i]
    cmd1 = kick_accel_cmd(ctx, i, a1, True, fr)
    cmd2 = kick_accel_cmd(ctx, i, a_first[g], True, fr)
    prep_ok = (max_kicks >= 2) & (s2[g] > s1)
    fallback = select(prep_ok, with_ok(cmd2, False), with_ok(cmd1, False))
    out = first_of([(~kickable, cmd_none(False, b.dtype)), (one_ok, cmd1), (two_ok, cmd2)], fallback)
    two = kickable & ~one_ok & (two_ok | prep_ok)
    return out, two
