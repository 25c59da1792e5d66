"""The goalie (hfo.md 7.3): positioning on the arc in front of its goal, moving there with back
dashes, and catching; own frame of the defense (its goal line at x' = -52.5)."""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import K_REACH, PEN_HW, PEN_X, catch_reach, cmd_none, first_of, select
from jaxsoccer.behaviours.high_level import ball_to_own_goal, basic_tackle, catch
from jaxsoccer.behaviours.kicking import smart_kick
from jaxsoccer.behaviours.movement import dash_signed, go_to, intercept, team_reach, turn_cmd
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import deg2rad, polar, safe_norm, wrap_angle

# goalie (spec 7.3), own frame of the defense: goal line x' = -52.5
GOALIE_LINE_X = -49.8
GOALIE_APEX_X = -59.5
GOALIE_Y_MAX = field.GOAL_HALF_WIDTH - 0.5
GOALIE_TACKLE_PROB = 0.8  # Bhv_GoalieChaseBall's Bhv_BasicTackle( 0.8, 90.0 )
# ------------------------------------------------------------------------------------ goalie


def goalie_move(ctx, i, target_own, thr):
    """Goalie positioning move (own frame): like go_to (back dashes allowed), but with the body held
    along the goal line (+-90 deg) and the remaining error pointing along it (within 20 deg) it
    slides by forward / backward dashes; once there it turns the body to the nearer of +-90 deg."""
    fr = ctx.frame(i)
    p, v, body = fr.pos[i], fr.vel[i], fr.body[i]
    d = ctx.decay[i]
    q = p + v / (1.0 - d)
    err = target_own - q
    dist = safe_norm(err)
    arrived = dist <= thr
    up = jnp.pi / 2.0
    off_a = wrap_angle(up - body)
    off_b = wrap_angle(-up - body)
    rel = jnp.where(jnp.abs(off_a) <= jnp.abs(off_b), off_a, off_b)
    along_line = jnp.abs(rel) <= deg2rad(20.0)
    lateral = along_line & (jnp.abs(err[0]) <= jnp.tan(deg2rad(20.0)) * jnp.abs(err[1]))  # error along the line
    ub = polar(jnp.ones_like(body), body)
    pw = jnp.clip(jnp.dot(err, ub) * (1.0 - d) / jnp.maximum(ctx.acc[i] / ctx.pp.max_dash_power, 1e-6), -ctx.pp.max_dash_power, ctx.pp.max_dash_power)
    slide = dash_signed(ctx, pw)
    settle = turn_cmd(ctx, i, rel, True)
    at_home = select(jnp.abs(rel) > deg2rad(10.0), settle, cmd_none(False, p.dtype))
    g = go_to(ctx, i, target_own, thr, ctx.pp.max_dash_power, back_ok=True)
    return first_of([(arrived, at_home), (lateral, slide)], g)


def goalie_position(ctx, i):
    """Spec 7.3 (4): basic position (own frame): x' = -49.8, y' where the line from the reference
    ball (5 cycles ahead, or the opponent's reach point if sooner) to (-59.5, 0) crosses it,
    clipped to +-6.51; near-post positions when the ball is wide near the goal line."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    _, _, opp_min = team_reach(ctx, i)
    k = jnp.minimum(opp_min, 5)
    ref = fr.ball_path[jnp.clip(k, 0, K_REACH - 1)]
    y = ref[1] * (GOALIE_LINE_X - GOALIE_APEX_X) / jnp.maximum(ref[0] - GOALIE_APEX_X, 1e-3)
    y = jnp.clip(y, -GOALIE_Y_MAX, GOALIE_Y_MAX)
    s = jnp.where(ref[1] >= 0, 1.0, -1.0)
    wide = (jnp.abs(ref[1]) > 10.0) & (ref[0] < -40.0)
    acute = wide & (ref[0] < GOALIE_LINE_X)
    tgt = jnp.where(
        acute,
        jnp.stack([jnp.asarray(-51.5, dt), s * field.GOAL_HALF_WIDTH]),
        jnp.where(wide, jnp.stack([jnp.asarray(GOALIE_LINE_X, dt), s * 6.91]), jnp.stack([jnp.asarray(GOALIE_LINE_X, dt), y])),
    )
    return tgt


def goalie(ctx, i):
    """Spec 7.3 goalie: (1) CATCH when the ball is within the catch reach - 0.05, inside the own
    penalty area shrunk by 1 m and the ban has expired; (2) kickable -> clear; (3) chase
    (intercept) when the ball's next position is within 8 m of the goal line and |y| < 10 (unless
    a teammate can kick it or an opponent reaches it >= 3 cycles sooner), when a shot is heading
    into the goal and we reach it first, or when our interception point is inside the penalty area
    and we are not slower than the opponents by >= 2 cycles (all only when the intercept table has
    a reachable point on the pitch); the chase starts as HFO's ``Bhv_GoalieChaseBall::execute``
    does, with agent2d's ``Bhv_BasicTackle(0.8)`` (an attacker holding the ball in front of the
    goalie, out of catch reach, is tackled away; the spec's summary in 7.3 leaves it out); (4)
    else the basic position."""
    fr = ctx.frame(i)
    pp = ctx.pp
    w = ctx.world
    b, vb = fr.ball_pos, fr.ball_vel
    P = ctx.num_players
    idx = jnp.arange(P)
    in_pen = (b[0] <= -PEN_X - 1.0) & (b[0] >= -field.HALF_LENGTH - 1.0) & (jnp.abs(b[1]) <= PEN_HW - 1.0)
    can_catch = (ctx.ball_dist[i] < catch_reach(pp)) & in_pen & (w.catch_ban[i] == 0) & ~ctx.frozen[i]
    self_min, mate_min, opp_min = team_reach(ctx, i)
    mates = (ctx.side == ctx.side[i]) & (idx != i) & w.enabled
    mate_kick = jnp.any(mates & ctx.kickable)
    bn = b + vb
    danger = (bn[0] < -field.HALF_LENGTH + 8.0) & (jnp.abs(bn[1]) < 10.0) & ~mate_kick & ~(opp_min + 3 <= self_min)
    shot_in = ball_to_own_goal(fr, pp.ball_decay) & (self_min <= opp_min) & ~mate_kick
    ipt = ctx.reach_pt[i] * fr.sign
    ipt_in = (ipt[0] <= -PEN_X) & (jnp.abs(ipt[1]) <= PEN_HW) & (self_min <= opp_min + 1) & ~mate_kick & (self_min < K_REACH)
    chase = (danger | shot_in | ipt_in) & (self_min < K_REACH)  # only with a reachable intercept
    catch_cmd = catch(ctx, i)
    clear_tgt = jnp.stack([jnp.asarray(-20.0, b.dtype), jnp.where(b[1] >= 0, 25.0, -25.0)]) * fr.sign
    clear = smart_kick(ctx, i, clear_tgt, pp.ball_speed_max, 0.5 * pp.ball_speed_max, 1)
    thr = jnp.clip(0.04 * ctx.ball_dist[i], 0.3, 1.0)
    pos_cmd = goalie_move(ctx, i, goalie_position(ctx, i), thr)
    tk = basic_tackle(ctx, i, GOALIE_TACKLE_PROB)
    chase_cmd = select(tk.needed & tk.ok, tk.cmd, intercept(ctx, i))
    return first_of([(can_catch, catch_cmd), (ctx.kickable[i], clear), (chase, chase_cmd)], pos_cmd)
