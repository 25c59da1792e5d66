"""Moving a player: turning, ``go_to`` (dash towards a point by its inertia stopping point), and
intercepting the ball with the intercept table; ``team_reach`` (who gets to the ball first)."""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import K_REACH, cmd_dash, cmd_none, cmd_turn, control_radius, first_of, own_state, select
from jaxsoccer.sim.vecmath import deg2rad, polar, rad2deg, safe_norm, vec_angle, wrap_angle

# ------------------------------------------------------------------------------------ primitives


def turn_cmd(ctx, i, rel_angle, ok=True):
    """TURN by ``rel_angle`` (radians) compensating the inertia (moment clipped to +-180 deg)."""
    speed = safe_norm(ctx.world.vel[i])
    moment = jnp.clip(rad2deg(rel_angle) * (1.0 + ctx.inertia[i] * speed), ctx.pp.minmoment, ctx.pp.maxmoment)
    return cmd_turn(moment, ok)


def turn_to_point(ctx, i, target_own, ok=True):
    fr, p, v, body = own_state(ctx, i)
    return turn_cmd(ctx, i, wrap_angle(vec_angle(target_own - (p + v)) - body), ok)


def dash_signed(ctx, power):
    """A forward (power > 0) or backward dash; backward as negative power where the server allows
    it (v15), else as a dash towards 180 deg (v19)."""
    neg_ok = jnp.asarray(ctx.pp.min_dash_power) < 0
    back = power < 0
    return cmd_dash(jnp.where(back & ~neg_ok, -power, power), jnp.where(back & ~neg_ok, 180.0, 0.0).astype(power.dtype))


def go_to(ctx, i, target_own, thr, power, back_ok=False, dir_thr=None):
    """Spec 4.1 go_to: no command (ok False) if the inertia stopping point is within ``thr`` (m) of
    ``target_own`` (own frame); else TURN towards it when the body is off by more than
    max(12 deg, asin(dir_thr / dist)) (``dir_thr`` defaults to ``thr``), else DASH with the power
    that puts the stopping point on the target (capped at ``power``). ``back_ok``: dash backwards
    when the target is behind within that tolerance."""
    fr, p, v, body = own_state(ctx, i)
    d = ctx.decay[i]
    q = p + v / (1.0 - d)
    err = target_own - q
    dist = safe_norm(err)
    arrived = dist <= thr
    ang = wrap_angle(vec_angle(err) - body)
    dthr = thr if dir_thr is None else dir_thr
    tol = jnp.maximum(deg2rad(12.0), jnp.arcsin(jnp.clip(dthr / jnp.maximum(dist, 1e-6), 0.0, 1.0)))
    back = jnp.asarray(back_ok) & (jnp.abs(ang) > jnp.pi - tol)
    need_turn = (jnp.abs(ang) > tol) & ~back
    ub = polar(jnp.ones_like(body), body)
    a_along = jnp.dot(err, ub) * (1.0 - d)
    pw = jnp.clip(a_along / jnp.maximum(ctx.acc[i] / ctx.pp.max_dash_power, 1e-6), -power, power)
    dash = dash_signed(ctx, pw)
    return first_of([(arrived, cmd_none(False, p.dtype)), (need_turn, turn_cmd(ctx, i, ang))], dash)


def intercept(ctx, i, thr=0.5, power=None):
    """Spec 4.1 intercept: go to the predicted ball position at the first cycle the player can
    reach it (the intercept table), full power, heading within the tolerance the table assumed
    (asin(control radius / distance)); when already there, face the ball. No command (ok False)
    when the ball is kickable."""
    fr, p, v, body = own_state(ctx, i)
    pw = ctx.pp.max_dash_power if power is None else power
    tgt = ctx.reach_pt[i] * fr.sign
    g = go_to(ctx, i, tgt, thr, pw, back_ok=ctx.goalie[i], dir_thr=control_radius(ctx, i, tgt))
    face = turn_to_point(ctx, i, fr.ball_pos, True)
    out = select(g.ok, g, face)
    return select(ctx.kickable[i], cmd_none(False, p.dtype), out)


def team_reach(ctx, i):
    """(self_min, mate_min, opp_min): intercept-table cycles of player i (its estimate of itself,
    ``ctx.reach``), its fastest teammate and the fastest opponent (its estimates of others,
    ``ctx.reach_other``; the same table unless ``intercept_model='librcsc'``), ``K_REACH`` when
    nobody."""
    P = ctx.num_players
    idx = jnp.arange(P)
    same = ctx.side == ctx.side[i]
    en = ctx.world.enabled
    r = ctx.reach_other
    mate = jnp.min(jnp.where(same & (idx != i) & en, r, K_REACH))
    opp = jnp.min(jnp.where(~same & en, r, K_REACH))
    return ctx.reach[i], mate, opp
