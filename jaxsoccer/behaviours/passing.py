"""Passing (hfo.md 4.3): receive-point candidates (direct, lead, through) per teammate, and PASS."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer.behaviours.context import (
    HFO_KICK_BUFFER,
    N_PATH,
    PASS_END_DIRECT,
    PASS_END_LEAD,
    PASS_END_THROUGH,
    cmd_none,
    kin_of,
    reach_ok,
    select,
    team_sets,
    with_ok,
)
from jaxsoccer.behaviours.evaluation import field_eval, in_play_area, ray_reach
from jaxsoccer.behaviours.kicking import smart_kick
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import safe_norm, safe_unit

# ------------------------------------------------------------------------------------ passing

# receive-point offsets relative to the receiver (own frame): direct, lead (8 dirs x 2), through
_LEAD = np.array([[r * np.cos(a), r * np.sin(a)] for r in (2.5, 5.0) for a in np.deg2rad(np.arange(8) * 45.0)])
_THROUGH = np.array([[r * np.cos(a), r * np.sin(a)] for r in (8.0, 12.0) for a in np.deg2rad([-30.0, 0.0, 30.0])])
PASS_OFFSETS = np.concatenate([np.zeros((1, 2)), _LEAD, _THROUGH]).astype(np.float32)  # (23, 2)
PASS_END = np.array([PASS_END_DIRECT] + [PASS_END_LEAD] * len(_LEAD) + [PASS_END_THROUGH] * len(_THROUGH), np.float32)


@struct.dataclass
class PassSet:
    """Pass candidates of player i: (R receivers, C receive points) arrays, own frame."""

    receiver: jax.Array  # (R,) slots
    point: jax.Array  # (R, C, 2)
    speed: jax.Array  # (R, C) first ball speed
    valid: jax.Array  # (R, C) safe (no opponent reaches the ball first, the receiver does)
    value: jax.Array  # (R, C) field evaluation E at the receive point
    forward_free: jax.Array  # (R,) direct pass forward with no opponent within 4 m of the point
    direct_ok: jax.Array  # (R,) a direct pass can be kicked (receiver valid, speed <= 3)


def _first_speed(d, v_end, decay, smax):
    """HFO's pass speed v0 = d (1 - decay) + v_end decay, v_end lowered to 0.8 while v0 > smax."""
    v_lo = (smax - d * (1.0 - decay)) / decay
    v_e = jnp.minimum(v_end, v_lo)
    ok = v_e >= 0.8 - 1e-6
    return d * (1.0 - decay) + jnp.maximum(v_e, 0.8) * decay, ok


def _ball_steps(d, v0, decay):
    """Cycles for a ball kicked at v0 to cover d (inf when it stops short)."""
    frac = d * (1.0 - decay) / jnp.maximum(v0, 1e-6)
    return jnp.where(frac < 1.0, jnp.ceil(jnp.log(jnp.maximum(1.0 - frac, 1e-9)) / jnp.log(decay)), jnp.inf)


def _pass_geometry(ctx, i, side):
    """Everything of :func:`pass_candidates` but the opponents' path test: (receivers, their
    validity, points (R, C, 2), distances, first speeds, speed ok, cycles to arrive, in the play
    area, the receiver gets there, field evaluation, the frame, opponent slots / valid)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    dt = fr.pos.dtype
    b = fr.ball_pos
    mi, mv, oi, ov = team_sets(ctx, i, side)
    mv = mv & (fr.pos[mi][:, 0] > -10.0)
    recv = fr.pos[mi] + fr.vel[mi]  # receiver next position (R, 2)
    pts = recv[:, None, :] + jnp.asarray(PASS_OFFSETS, dt)[None]  # (R, C, 2)
    d = safe_norm(pts - b)
    v_end = jnp.asarray(PASS_END, dt)[None, :]
    smax = jnp.asarray(pp.ball_speed_max, dt)
    v0, sp_ok = _first_speed(d, v_end, pp.ball_decay, smax)
    nb = _ball_steps(d, v0, pp.ball_decay)  # (R, C)
    in_area = in_play_area(pts, fr.sign, 1.0)
    # receiver: can it get there by the ball's arrival (+1)?
    rk = kin_of(ctx, fr, mi)
    rr = ctx.kick_area[mi] - HFO_KICK_BUFFER
    # each receiver against its own points: receiver axis last, (C, R)
    r_ok = reach_ok(rk, jnp.swapaxes(pts, 0, 1), jnp.minimum(nb, 1e4).T, rr, 1.0).T  # (R, C)
    og = ctx.goalie[oi] & ov
    value, _ = field_eval(pts.reshape(-1, 2), fr.pos[oi], ov, og, jnp.zeros((pts.shape[0] * pts.shape[1],), bool))
    value = value.reshape(pts.shape[:2])
    cheap = mv[:, None] & sp_ok & in_area & r_ok & (nb <= N_PATH)
    return mi, mv, pts, d, v0, sp_ok, nb, in_area, cheap, value, fr, oi, ov


def _paths_reached(ctx, fr, oi, ov, pts, d, v0, nb):
    """Whether an opponent reaches the ball on its way to each point ``pts`` (J, 2) kicked at
    ``v0`` (J,), arriving after ``nb`` cycles (radius kickable or catch + 0.2 m): (J,) bool."""
    pp = ctx.pp
    dt = fr.pos.dtype
    b = fr.ball_pos
    u = safe_unit(pts - b)
    n = jnp.arange(1, N_PATH + 1, dtype=dt)
    travel = v0[..., None] * (1.0 - pp.ball_decay**n) / (1.0 - pp.ball_decay)  # (J, N)
    travel = jnp.minimum(travel, d[..., None])
    mask = n <= jnp.minimum(nb, N_PATH)[..., None]
    og = ctx.goalie[oi] & ov
    ((g_r, f_r),) = ray_reach(kin_of(ctx, fr, oi), ov, og, b, u, travel[:, None, :], n, mask[:, None, :], ctx.kick_area[oi], pp.catchable_area_l, 0.2)
    return g_r[:, 0] | f_r[:, 0]


def _pass_set(mi, mv, pts, v0, sp_ok, in_area, value, fr, oi, ov, valid):
    od = safe_norm(pts[:, 0, None, :] - fr.pos[oi][None, :, :])  # (R, O)
    free4 = jnp.all(~ov[None, :] | (od > 4.0), -1)
    forward_free = mv & sp_ok[:, 0] & free4 & (pts[:, 0, 0] > fr.ball_pos[0]) & in_area[:, 0]
    return PassSet(receiver=mi, point=pts, speed=v0, valid=valid, value=value, forward_free=forward_free, direct_ok=mv & sp_ok[:, 0])


def pass_candidates(ctx, i, side=None) -> PassSet:
    """Direct / lead / through pass candidates to every teammate (spec 4.3 PASS): receive speeds
    1.5 / 1.0 / 0.8, first speed from HFO's formula, safe when the receiver can reach the point
    by the ball's arrival (+1 cycle) and no opponent reaches the ball path before that (radius
    kickable or catch + 0.2 m)."""
    mi, mv, pts, d, v0, sp_ok, nb, in_area, cheap, value, fr, oi, ov = _pass_geometry(ctx, i, side)
    RC = pts.shape[0] * pts.shape[1]
    reached = _paths_reached(ctx, fr, oi, ov, pts.reshape(RC, 2), d.reshape(RC), v0.reshape(RC), nb.reshape(RC)).reshape(pts.shape[:2])
    return _pass_set(mi, mv, pts, v0, sp_ok, in_area, value, fr, oi, ov, cheap & ~reached)


PASS_TOP_K = 8  # candidates path-tested first by :func:`best_pass`


def best_pass(ctx, i, side=None):
    """The best safe pass among :func:`pass_candidates`: (the pass set, its flat index into
    (R, C), found). The same answer as ``argmax(where(valid, value, -inf))`` over the dense set
    (index 0 when none is safe), found cheaper: the opponents' path test runs on the
    ``PASS_TOP_K`` highest-valued candidates that pass the other tests, in value order (ties by
    index), and on all of them only where none of those is safe and more remain (``sparse_cond``,
    the dense form under ``ctx.dense``). The returned set's ``valid`` is None: it is not computed
    for every candidate."""
    mi, mv, pts, d, v0, sp_ok, nb, in_area, cheap, value, fr, oi, ov = _pass_geometry(ctx, i, side)
    RC = pts.shape[0] * pts.shape[1]
    pf, df, vf, nf, cf, ef = pts.reshape(RC, 2), d.reshape(RC), v0.reshape(RC), nb.reshape(RC), cheap.reshape(RC), value.reshape(RC)
    K = min(PASS_TOP_K, RC)
    top = jax.lax.top_k(jnp.where(cf, ef, -jnp.inf), K)[1]  # ties: the lower index first
    ok = cf[top] & ~_paths_reached(ctx, fr, oi, ov, pf[top], df[top], vf[top], nf[top])
    hit = jnp.argmax(ok)

    # the branches get everything batched through their argument (sparse_cond's contract)
    def all_paths(x):
        c, j, pf, df, vf, nf, cf, ef = x[:8]
        _, _, oj, oq = team_sets(c, j, side)
        valid = cf & ~_paths_reached(c, c.frame(j), oj, oq, pf, df, vf, nf)
        k = jnp.argmax(jnp.where(valid, ef, -jnp.inf))
        return k.astype(jnp.int32), valid[k]

    def from_top(x):
        top, ok, hit = x[8:]
        return jnp.where(ok[hit], top[hit], 0).astype(jnp.int32), ok[hit]

    need_all = ~ok[hit] & (jnp.sum(cf) > K)
    x = (ctx, jnp.asarray(i, jnp.int32), pf, df, vf, nf, cf, ef, top, ok, hit)
    kp, found = sparse_cond(need_all, all_paths, from_top, x, chunk=8, dense=ctx.dense)
    return _pass_set(mi, mv, pts, v0, sp_ok, in_area, value, fr, oi, ov, None), kp, found


def forced_pass_point(ctx, i, mate):
    """Forced direct pass (spec 4.3): the receiver's predicted position p + v / 0.4 * 2 (own frame),
    and HFO's first speed (v_end 1.5 lowered to 0.8 while above 3)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    q = fr.pos[mate] + fr.vel[mate] / 0.4 * 2.0
    d = safe_norm(q - fr.ball_pos)
    v0, _ = _first_speed(d, jnp.asarray(PASS_END_DIRECT, q.dtype), pp.ball_decay, jnp.asarray(pp.ball_speed_max, q.dtype))
    return q, jnp.minimum(v0, pp.ball_speed_max)


def pass_to(ctx, i, mate, side=None):
    """PASS(mate slot) (spec 4.3): the best safe direct / lead / through pass to ``mate``, else a
    forced direct pass; smart_kick(point, v0, 0.96 v0, 3). ok False when not kickable, when the
    receiver is not a valid teammate (not enabled, other team, itself, x < -10 in its frame) or
    the kick planner fails; True whenever the player collided with the ball."""
    return pass_to_info(ctx, i, mate, side)[0]


def valid_receiver(ctx, i, mate):
    """Whether slot ``mate`` can receive PASS from player i: an enabled teammate other than i with
    x > -10 in their frame."""
    P = ctx.num_players
    mate = jnp.asarray(mate, jnp.int32)
    mc = jnp.clip(mate, 0, P - 1)
    x = ctx.frame(i).pos[mc, 0]
    return (mate >= 0) & (mate < P) & (mate != i) & (ctx.side[mc] == ctx.side[i]) & ctx.world.enabled[mc] & (x > -10.0)


def pass_to_info(ctx, i, mate, side=None):
    """(:func:`pass_to`'s command, its receive point in world metres)."""
    fr = ctx.frame(i)
    mate = jnp.asarray(mate, jnp.int32)
    ps = pass_candidates(ctx, i, side)
    sel = ps.receiver == mate  # (R,)
    val = jnp.where(sel[:, None] & ps.valid, ps.value, -jnp.inf)
    flat = jnp.argmax(val.reshape(-1))
    C = ps.point.shape[1]
    r, c = flat // C, flat % C
    have = jnp.isfinite(val.reshape(-1)[flat])
    fq, fv = forced_pass_point(ctx, i, mate)
    pt = jnp.where(have, ps.point[r, c], fq)
    v0 = jnp.where(have, ps.speed[r, c], fv)
    cmd = smart_kick(ctx, i, pt * fr.sign, v0, 0.96 * v0, 3)
    valid_mate = valid_receiver(ctx, i, mate)
    cmd = select(valid_mate, cmd, cmd_none(False, pt.dtype))
    return with_ok(cmd, (cmd.ok & valid_mate) | ctx.world.coll_ball[i]), pt * fr.sign
