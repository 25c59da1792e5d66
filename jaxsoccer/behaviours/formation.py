"""Positioning (hfo.md 7.2): agent2d's formations as least-squares fits, the offside line,
recovery mode and the dash power of off-ball movement."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import BIG, K_REACH, ball_path
from jaxsoccer.physics import per_player
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import safe_norm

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


def offside_line(ctx):
    """World x of the offense's offside line: the deeper of the ball and the second-deepest
    defender (the ball when there are fewer than two defenders)."""
    w = ctx.world
    dx = jnp.where((ctx.side < 0) & w.enabled, w.pos[:, 0], -BIG)
    second = jnp.sort(dx)[-2] if ctx.num_players >= 2 else jnp.asarray(-BIG, dx.dtype)
    return jnp.maximum(w.ball_pos[0], second)


def formation_home(ctx, i):
    """Spec 7.2 home position of player i (world frame, metres): the linear formation of its team
    at the reference ball position (the predicted ball at the earliest reach cycle of anybody),
    clipped into the HFO area; offense homes at most at the offside line - 1 m."""
    w = ctx.world
    dt = w.pos.dtype
    kmin = jnp.min(jnp.where(w.enabled, ctx.reach, K_REACH))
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
    """Spec 7.2 normal dash power: 100 for the last field player of its team with the ball less
    than 20 m ahead of it; recovery mode -> max(0, stamina_inc - 25); a teammate has the ball
    within 20 m -> min(1.1 stamina_inc, 100); else min(1.7 stamina_inc, 100) (about 77)."""
    w = ctx.world
    pp = ctx.pp
    fr = ctx.frame(i)
    P = ctx.num_players
    idx = jnp.arange(P)
    inc = w.recovery[i] * per_player(pp.stamina_inc_max, P, w.pos.dtype)[i]
    mates = (ctx.side == ctx.side[i]) & w.enabled & ~ctx.goalie
    line = jnp.min(jnp.where(mates, fr.pos[:, 0], BIG))
    last = fr.pos[i, 0] <= line + 1e-6
    ball_near = fr.ball_pos[0] < fr.pos[i, 0] + 20.0
    mate_ball = jnp.any(mates & (idx != i) & ctx.kickable & (safe_norm(fr.pos - fr.pos[i]) < 20.0))
    normal = jnp.where(mate_ball, jnp.minimum(1.1 * inc, 100.0), jnp.minimum(1.7 * inc, 100.0))
    return jnp.where(recovery_mode(ctx, i), jnp.maximum(0.0, inc - 25.0), jnp.where(last & ball_near & ~ctx.goalie[i], pp.max_dash_power, normal))


def home_and_power(ctx, i):
    """(formation home (world metres), normal dash power) of player i, spec 7.2."""
    return formation_home(ctx, i), normal_dash_power(ctx, i)
