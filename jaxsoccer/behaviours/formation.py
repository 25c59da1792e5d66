"""Positioning (hfo.md 7.2): agent2d's formations as least-squares fits, the offside line,
recovery mode and the dash power of off-ball movement."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import BIG, K_REACH, ball_path
from jaxsoccer.physics import per_player
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import deg2rad, wrap_angle

# ------------------------------------------------------------------------------------ formation

# Spec 7.2: least-squares fits of agent2d's formations, world frame, ball (bx, by):
# home = (cx_bx bx + cx_by by + cx_0, cy_bx bx + cy_by by + cy_0). Offense: offense/normal
# formation; defense: defense formation. Unums the spec does not list (offense 3, 2, 4, 5;
# defense 11, 9, 10: only with 7+ / 9+ players) get positions of our own choice (marked *).
OFFENSE_FORMATION = {
    11: (0.61, 0.0, 14.7, 0.0, 0.56, 0.0),
    7: (0.78, 0.14, 0.0, 0.12, 0.45, -12.7),
    8: (0.78, -0.14, 0.0, -0.12, 0.45, 12.7),
    9: (0.75, 0.0, 10.0, 0.32, 0.29, -27.4),
    10: (0.75, 0.0, 10.0, -0.32, 0.29, 27.4),
    6: (0.63, 0.0, -5.3, 0.0, 0.50, 0.0),
    3: (0.63, 0.0, -5.3, 0.0, 0.50, -10.0),  # *
    2: (0.63, 0.0, -5.3, 0.0, 0.50, 10.0),  # *
    4: (0.50, 0.0, -12.0, 0.0, 0.40, -15.0),  # *
    5: (0.50, 0.0, -12.0, 0.0, 0.40, 15.0),  # *
}
DEFENSE_FORMATION = {
    1: (0.0, 0.0, 50.0, 0.0, 0.0, 0.0),
    2: (0.73, 0.0, 12.3, -0.07, 0.35, 6.5),
    3: (0.73, 0.0, 12.3, 0.07, 0.35, -6.5),
    4: (0.78, 0.02, 10.7, -0.20, 0.32, 18.5),
    5: (0.78, -0.02, 10.7, 0.20, 0.32, -18.5),
    6: (0.74, 0.0, 6.9, 0.0, 0.44, 0.0),
    7: (0.77, 0.05, 1.8, -0.07, 0.36, 12.5),
    8: (0.77, -0.05, 1.8, 0.07, 0.36, -12.5),
    11: (0.70, 0.0, 0.0, 0.0, 0.40, 0.0),  # *
    9: (0.70, 0.0, -3.0, 0.0, 0.35, 20.0),  # *
    10: (0.70, 0.0, -3.0, 0.0, 0.35, -20.0),  # *
}


def _formation_table():
    t = np.zeros((2, 12, 6), np.float32)
    for u, c in OFFENSE_FORMATION.items():
        t[0, u] = c
    for u, c in DEFENSE_FORMATION.items():
        t[1, u] = c
    return t


_FORMATION = _formation_table()


def _second_lowest(x, mask):
    """librcsc's (first, second) lowest of ``x`` over ``mask``, both starting at 0."""
    v = jnp.sort(jnp.where(mask, x, BIG))
    first = jnp.minimum(v[0], 0.0)
    second = jnp.minimum(v[1], 0.0) if x.shape[0] >= 2 else jnp.asarray(0.0, x.dtype)
    return first, jnp.maximum(first, second)


def their_defense_line(ctx, i):
    """librcsc's ``theirDefenseLineX`` (= the offside line) for player i, own frame, with full
    state: the second-deepest opponent (x corrected by its velocity as librcsc does for fresh
    observations; 0 at least), the deepest one when the opponents have no goalie and the ball is
    between x = 20 and their penalty line, and the ball's next position when it is deeper.
    librcsc's smoothing against its previous line (fewer than 11 players) is left out."""
    fr = ctx.frame(i)
    opps = (ctx.side != ctx.side[i]) & ctx.world.enabled
    rate = jnp.where(fr.ball_vel[0] < -1.0, 0.8, 0.25) * 1.05  # defaultPlayerSpeedMax
    vx = fr.vel[:, 0]
    facing = jnp.abs(wrap_angle(fr.body)) < deg2rad(100.0)
    x = fr.pos[:, 0] + jnp.where(vx > 0.0, jnp.minimum(0.8, vx / ctx.decay), jnp.where(facing, 1.5 * rate, 0.0))
    neg_first, neg_second = _second_lowest(-x, opps)
    first, second = -neg_first, -neg_second
    has_goalie = jnp.any(opps & ctx.goalie)
    pen_x = field.HALF_LENGTH - field.PENALTY_AREA_LENGTH
    line = jnp.where(~has_goalie & (fr.ball_pos[0] > 20.0) & (fr.ball_pos[0] < pen_x) & (first < pen_x), first, second)
    line = jnp.maximum(line, 0.0)
    return jnp.maximum(line, fr.ball_pos[0] + fr.ball_vel[0])


def our_defense_line(ctx, i):
    """librcsc's ``ourDefenseLineX`` for player i, own frame: the second-deepest player of its team
    (self and goalie included; 0 at most), the deepest one when the team has no goalie and it is
    in front of the own penalty line, and the ball when it is deeper (no smoothing)."""
    fr = ctx.frame(i)
    mates = (ctx.side == ctx.side[i]) & ctx.world.enabled
    first, second = _second_lowest(fr.pos[:, 0], mates)
    pen_x = -(field.HALF_LENGTH - field.PENALTY_AREA_LENGTH)
    line = jnp.where(~jnp.any(mates & ctx.goalie) & (first > pen_x), first, second)
    return jnp.minimum(line, fr.ball_pos[0])


def offside_line(ctx):
    """World x of the offense's offside line (:func:`their_defense_line` of an offense player)."""
    i = ctx.offense_slots[0] if ctx.offense_slots else 0
    return their_defense_line(ctx, i)


def formation_home(ctx, i):
    """Spec 7.2 home position of player i (world frame, metres): the linear formation of its team
    at the reference ball position (the predicted ball at the earliest reach cycle of anybody),
    clipped into the HFO area; offense homes at most at the offside line - 1 m."""
    w = ctx.world
    dt = w.pos.dtype
    others = w.enabled & (jnp.arange(ctx.num_players) != i)
    kmin = jnp.minimum(ctx.reach[i], jnp.min(jnp.where(others, ctx.reach_other, K_REACH)))
    ref = ball_path(w.ball_pos, w.ball_vel, jnp.minimum(kmin, K_REACH - 1), ctx.pp.ball_decay)
    team = (ctx.side[i] < 0).astype(jnp.int32)
    c = jnp.asarray(_FORMATION, dt)[team, jnp.clip(ctx.unum[i], 0, 11)]
    bx, by = ref[0], ref[1]
    hx = c[0] * bx + c[1] * by + c[2]
    hy = c[3] * bx + c[4] * by + c[5]
    hx = jnp.where(team == 0, jnp.minimum(hx, offside_line(ctx) - 1.0), hx)
    hx = jnp.clip(hx, 0.0, field.HALF_LENGTH)
    hy = jnp.clip(hy, -field.HALF_WIDTH, field.HALF_WIDTH)
    return jnp.stack([hx, hy])


def recovery_mode(ctx, i):
    """agent2d's stamina recovery mode (spec 7.2): entered below 50 % stamina, left above 70 %;
    the previous cycle's flag is column 3 of ``ctx.memory``."""
    st = ctx.world.stamina[i]
    smax = ctx.pp.stamina_max
    prev = ctx.memory[i, 3] > 0.5
    return (st < 0.5 * smax) | (prev & (st <= 0.7 * smax))


def normal_dash_power(ctx, i):
    """agent2d's ``Strategy::get_normal_dash_power`` (spec 7.2), its branches in its order: 100
    behind the own defense line with the ball less than 20 m in front of it; recovery mode ->
    max(0, stamina_inc - 25); a kickable teammate and the ball within 20 m -> min(1.1 stamina_inc,
    100); beyond the offside line -> 100; the ball beyond x = 25, 10 m ahead and both our reach
    cycles 6 ahead of the opponents' -> bound(10, 0.5 stamina_inc, 100); else min(1.7 stamina_inc,
    100) (about 77)."""
    w = ctx.world
    pp = ctx.pp
    fr = ctx.frame(i)
    P = ctx.num_players
    idx = jnp.arange(P)
    inc = w.recovery[i] * per_player(pp.stamina_inc_max, P, w.pos.dtype)[i]
    x, bx = fr.pos[i, 0], fr.ball_pos[0]
    line = our_defense_line(ctx, i)
    behind = (line > x) & (bx < line + 20.0)
    mates = (ctx.side == ctx.side[i]) & w.enabled & (idx != i)
    opps = (ctx.side != ctx.side[i]) & w.enabled
    mate_ball = jnp.any(mates & ctx.kickable) & (ctx.ball_dist[i] < 20.0)
    offside = x > their_defense_line(ctx, i)
    opp_min = jnp.min(jnp.where(opps, ctx.reach_other, K_REACH))
    mate_min = jnp.min(jnp.where(mates, ctx.reach_other, K_REACH))
    ahead = (bx > 25.0) & (bx > x + 10.0) & (ctx.reach[i] < opp_min - 6) & (mate_min < opp_min - 6)
    full = pp.max_dash_power
    return first_value(
        [
            (behind, full),
            (recovery_mode(ctx, i), jnp.maximum(0.0, inc - 25.0)),
            (mate_ball, jnp.minimum(1.1 * inc, full)),
            (offside, full),
            (ahead, jnp.clip(0.5 * inc, 0.1 * full, full)),
        ],
        jnp.minimum(1.7 * inc, full),
    )


def first_value(pairs, default):
    """The value of the first (condition, value) pair whose condition holds, else ``default``."""
    out = default
    for cond, val in reversed(pairs):
        out = jnp.where(cond, val, out)
    return out


def home_and_power(ctx, i):
    """(formation home (world metres), normal dash power) of player i, spec 7.2."""
    return formation_home(ctx, i), normal_dash_power(ctx, i)
