"""Scoring plans: agent2d's field evaluation of an end point and the ray-reach test (can an
opponent reach a moving ball before it arrives)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer.behaviours.context import COS12, GOAL_HW, GOAL_X, PEN_HW, PEN_X, SHOOTABLE_DIST, Kin, dash_dist
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import deg2rad, safe_norm

# ------------------------------------------------------------------------------------ evaluation


def field_eval(pts, opp_pos, opp_valid, opp_goalie, holder_self, catch_r=1.2, kick_r=1.085):
    """Spec 4.3 field evaluation E of states with the ball at ``pts`` (M, 2) (own frame):
    x + max(0, 40 - |ball - (52.5, 0)|) + 1e6 [shootable] (+ 5e5 more if the holder is self).
    Shootable: within 17 m of the goal centre and some direction to the goal (9 directions between
    the posts inset 0.5 m) at least 20 deg (15 deg for others) from every opponent within 20 m
    after subtracting its hide angle asin(r / d) (r: catch radius for a goalie, else kickable).
    Angles are compared through cosines (no atan2 / asin in the (M, 9, O) part).
    Returns (E (M,), shootable (M,))."""
    dt = pts.dtype
    goal = jnp.asarray([GOAL_X, 0.0], dt)
    dg = safe_norm(pts - goal)
    e = pts[:, 0] + jnp.maximum(0.0, 40.0 - dg)
    gy = jnp.linspace(-GOAL_HW + 0.5, GOAL_HW - 0.5, 9).astype(dt)
    gx = GOAL_X - pts[:, 0:1]  # (M, 1)
    gyy = gy[None, :] - pts[:, 1:2]  # (M, 9)
    gn = jnp.sqrt(gx * gx + gyy * gyy)
    ux, uy = gx / gn, gyy / gn  # (M, 9)
    ox = opp_pos[None, :, 0] - pts[:, 0:1]  # (M, O)
    oy = opp_pos[None, :, 1] - pts[:, 1:2]
    od = jnp.sqrt(jnp.maximum(ox * ox + oy * oy, 1e-12))
    vx, vy = ox / od, oy / od
    r = jnp.where(opp_goalie, catch_r, kick_r)[None, :]
    sh = jnp.clip(r / od, 0.0, 1.0)  # sin(hide)
    ch = jnp.sqrt(1.0 - sh * sh)
    thr = jnp.where(holder_self, deg2rad(20.0), deg2rad(15.0))[:, None]  # (M, 1)
    # |angle(goal dir) - angle(opp)| >= thr + hide  <=>  cos(diff) <= cos(thr + hide)
    lim_ang = thr + jnp.arcsin(sh)  # (M, O): small array
    cos_lim = jnp.where(lim_ang >= jnp.pi, -1.0, jnp.cos(jnp.minimum(lim_ang, jnp.pi)))
    del ch
    cosd = ux[:, :, None] * vx[:, None, :] + uy[:, :, None] * vy[:, None, :]  # (M, 9, O)
    near = opp_valid[None, :] & (od < 20.0)
    clear = jnp.all(~near[:, None, :] | (cosd <= cos_lim[:, None, :]), -1)  # (M, 9)
    shootable = (dg <= SHOOTABLE_DIST) & jnp.any(clear, -1)
    return e + jnp.where(shootable, 1e6 + jnp.where(holder_self, 5e5, 0.0), 0.0), shootable


def in_play_area(pts, sign, margin):
    """Ball inside the HFO area of the own frame (offense x in [0, 52.5], defense [-52.5, 0])."""
    return in_play_area_xy(pts[..., 0], pts[..., 1], sign, margin)


def in_play_area_xy(x, y, sign, margin):
    """:func:`in_play_area` of the points (x, y) given as two arrays."""
    lo = jnp.where(sign > 0, 0.0, -field.HALF_LENGTH) + margin
    hi = jnp.where(sign > 0, field.HALF_LENGTH, 0.0) - margin
    return (x >= lo) & (x <= hi) & (jnp.abs(y) <= field.HALF_WIDTH - margin)


def ray_reach(kin: Kin, q_valid, q_goalie, origin, u, t, n, step_mask, kick_r, catch_r, buffer, extras=(0.0,)):
    """Reach test along straight ball paths (dense, the planners' inner loop).

    Paths start at ``origin`` (2,) along unit directions ``u`` (J, 2); the ball has travelled
    ``t`` (J, S, N) metres at the steps ``n`` (N,) (cycles after the kick, >= 1); ``step_mask``
    (J, S, N) selects the steps that count. Players: ``kin`` (Q), ``q_valid`` / ``q_goalie`` (Q,).
    Radius: ``catch_r`` for a goalie inside the penalty area it defends (own frame x >= 36,
    |y| <= 20.16), else ``kick_r`` (Q,), plus ``buffer``. Returns, for every entry of ``extras``
    (cycles added to the players' time, >= 0), (goalie_reaches (J, S), field_reaches (J, S)).

    The model is exactly that of :func:`reach_ok`, rewritten for speed: the players' drift is
    projected on each direction once (Q, N, J); in the (Q, N, S, J) part every turn level k is
    "inside its cone and inside the disc of radius r + dash_dist(n - k)", all tested on squared
    quantities (no square roots, no divisions), so XLA fuses it into few loops.

    Layout (performance): the big part is laid out (Q, N, S, J) with the path axis J minor, so
    XLA's CPU loops vectorise along J, and the per-(player, step) tables (drift, dash distances:
    powers) are materialised once (``lax.optimization_barrier``) instead of being recomputed
    inside the big fused loop for every path. Element for element the arithmetic is unchanged
    (bit-identical results; tests/test_perf_equivalence.py compares with the original layout).
    """
    dn = kin.decay[:, None] ** n[None, :]  # (Q, N)
    fd = (1.0 - dn) / (1.0 - kin.decay)[:, None]
    Dx = kin.pos[:, 0][:, None] + kin.vel[:, 0][:, None] * fd - origin[0]  # (Q, N)
    Dy = kin.pos[:, 1][:, None] + kin.vel[:, 1][:, None] * fd - origin[1]
    ux, uy = u[:, 0], u[:, 1]  # (J,)
    a = ux[None, None, :] * Dx[..., None] + uy[None, None, :] * Dy[..., None]  # (Q, N, J) along-ray coordinate of the drift point
    h2 = jnp.maximum((Dx * Dx + Dy * Dy)[..., None] - a * a, 0.0)
    ubx, uby = kin.ub[:, 0], kin.ub[:, 1]
    e = ux[None, :] * ubx[:, None] + uy[None, :] * uby[:, None]  # (Q, J)
    f = Dx * ubx[:, None] + Dy * uby[:, None]  # (Q, N)
    r_out = jnp.broadcast_to(kick_r + buffer, q_valid.shape)
    r_pen = jnp.where(q_goalie, catch_r + buffer, r_out)
    tables = []
    for x in extras:
        m = n[None, :] + x  # (1, N)
        dd = [dash_dist(kin.acc[:, None], kin.decay[:, None], m - k) for k in (0.0, 1.0, 2.0, 3.0)]  # (Q, N)
        tables.append([(((r_pen[:, None] + y) ** 2), ((r_out[:, None] + y) ** 2)) for y in dd])
    a, h2, e, f, tables = jax.lax.optimization_barrier((a, h2, e, f, tables))
    T = jnp.transpose(t, (2, 1, 0))[None]  # (1, N, S, J)
    dtv = T - a[:, :, None, :]
    d2 = dtv * dtv + h2[:, :, None, :]
    dot = T * e[:, None, None, :] - f[:, :, None, None]
    dot2 = dot * dot
    fwd = dot >= 0.0
    px = origin[0] + ux * T
    py = origin[1] + uy * T
    c4 = lambda v: v[:, None, None, None]
    pen = c4(q_goalie) & ((px >= PEN_X) & (jnp.abs(py) <= PEN_HW))  # (Q, N, S, J)
    r2 = jnp.where(pen, c4(r_pen * r_pen), c4(r_out * r_out))
    # turn levels: 0 within max(12 deg, asin(r / d)) of the body (or its reverse with back dashes)
    c0 = (fwd | c4(kin.back_ok)) & ((dot2 >= (COS12 * COS12) * d2) | (dot2 >= d2 - r2))

    def within(cm):  # angle <= acos(cm)  <=>  dot >= |rel| cm
        cm = c4(cm)
        c2 = cm * cm
        return jnp.where(cm >= 0.0, fwd & (dot2 >= c2 * d2), fwd | (dot2 <= c2 * d2))

    c1 = within(kin.cos_mt)
    c2 = within(kin.cos_mt2)
    live = jnp.transpose(step_mask, (2, 1, 0))[None] & c4(q_valid)
    out = []
    for tab in tables:
        R2 = [jnp.where(pen, tp[:, :, None, None], to[:, :, None, None]) for tp, to in tab]
        ok = (c0 & (d2 <= R2[0])) | (c1 & (d2 <= R2[1])) | (c2 & (d2 <= R2[2])) | (d2 <= R2[3])
        any_n = jnp.any(ok & live, 1)  # (Q, S, J)
        g = jnp.any(any_n & q_goalie[:, None, None], 0)
        fl = jnp.any(any_n & ~q_goalie[:, None, None], 0)
        out.append((g.T, fl.T))
    return out
