"""HFO's high-level and mid-level actions as behaviours (hfo.md 4): NOOP, REORIENT, CATCH,
GO_TO_BALL, MOVE_TO, KICK_TO, DRIBBLE_TO, INTERCEPT, and MOVE with its tackle."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.behaviours.context import CATCH_AIM_DEG, GOAL_HW, GOAL_X, TACKLE_PROB_MOVE, cmd_catch, cmd_none, cmd_tackle, first_of, own_state, select, with_ok
from jaxsoccer.behaviours.dribbling import dribble_to, opponent_kickable
from jaxsoccer.behaviours.formation import home_and_power
from jaxsoccer.behaviours.kicking import smart_kick
from jaxsoccer.behaviours.movement import go_to, intercept, team_reach, turn_cmd
from jaxsoccer.sim.vecmath import deg2rad, polar, rad2deg, rotate, safe_atan2, vec_angle, wrap_angle

# ------------------------------------------------------------------------------------ behaviours


def noop(ctx, i):
    """NOOP: nothing (ok False)."""
    return cmd_none(False, ctx.world.pos.dtype)


def reorient(ctx, i):
    """REORIENT: with full state nothing to do (ok False) unless frozen (ok True)."""
    return cmd_none(ctx.frozen[i], ctx.world.pos.dtype)


def catch(ctx, i):
    """CATCH aimed as HFO's client does (spec 4.0): the ball's relative angle + 22.62 deg. ok True
    iff goalie and not frozen (whatever the server's outcome)."""
    fr, p, v, body = own_state(ctx, i)
    rel = rad2deg(wrap_angle(vec_angle(fr.ball_pos - p) - body)) + CATCH_AIM_DEG
    rel = jnp.where(rel > 180.0, rel - 360.0, rel)
    return cmd_catch(rel, ctx.goalie[i] & ~ctx.frozen[i])


def go_to_ball(ctx, i):
    """GO_TO_BALL: go_to(ball, 0.25, 100), no interception prediction."""
    fr = ctx.frame(i)
    c = go_to(ctx, i, fr.ball_pos, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def move_to(ctx, i, target_world):
    """MOVE_TO(x, y) (world-frame metres): go_to(target, 0.25, 100)."""
    fr = ctx.frame(i)
    c = go_to(ctx, i, jnp.asarray(target_world) * fr.sign, 0.25, ctx.pp.max_dash_power)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def kick_to(ctx, i, target_world, speed):
    """KICK_TO(x, y, speed) (world-frame metres, m/cycle): smart_kick(target, s, 0.99 s, 3)."""
    s = jnp.asarray(speed, ctx.world.pos.dtype)
    return smart_kick(ctx, i, jnp.asarray(target_world), s, 0.99 * s, 3)


def dribble_to_behaviour(ctx, i, target_world):
    """DRIBBLE_TO(x, y) (world-frame metres): dribble_to(target, 1.0, 100, 2)."""
    fr = ctx.frame(i)
    c = dribble_to(ctx, i, jnp.asarray(target_world) * fr.sign, 1.0, ctx.pp.max_dash_power, 2)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def intercept_behaviour(ctx, i):
    """INTERCEPT: intercept(); ok its value, or a post collision."""
    c = intercept(ctx, i)
    return with_ok(c, c.ok | ctx.world.coll_post[i])


def tackle_choice(ctx, i):
    """(success probability, best tackle direction in degrees): of 13 directions in [-180, 180]
    the one whose resulting ball velocity points furthest towards +x of the own frame."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    prob = 1.0 - jnp.minimum(ph.tackle_fail_prob(ctx.world, pp)[i], 1.0)
    bb = rotate(fr.ball_pos - p, -body)
    args = jnp.asarray(np.deg2rad(np.arange(-180.0, 181.0, 30.0)), p.dtype)
    eff = (pp.max_back_tackle_power + (pp.max_tackle_power - pp.max_back_tackle_power) * (1.0 - jnp.abs(args) / jnp.pi)) * pp.tackle_power_rate
    eff = eff * (1.0 - 0.5 * jnp.abs(safe_atan2(bb[1], bb[0])) / jnp.pi)
    vout = fr.ball_vel + polar(eff, body + args)
    k = jnp.argmax(vout[:, 0])
    return prob, rad2deg(args[k])


def ball_to_own_goal(fr, decay):
    """The free ball crosses the own goal line (x = -52.5) between the posts (+1 m)."""
    b, vb = fr.ball_pos, fr.ball_vel
    moving_in = vb[0] < -1e-6
    t = (-GOAL_X - b[0]) / jnp.where(moving_in, vb[0], -1.0)  # distance-scaled steps
    y = b[1] + vb[1] * t
    reach = (b[0] - (-GOAL_X)) <= -vb[0] / (1.0 - decay)  # enough roll to arrive
    return moving_in & reach & (jnp.abs(y) <= GOAL_HW + 1.0)


def move(ctx, i, home_world=None, power=None, tackle_prob=TACKLE_PROB_MOVE):
    """MOVE (spec 4.3/4.4): (1) TACKLE if its success probability >= 0.8 and needed (an opponent
    can kick the ball, the ball is heading into the own goal, or an opponent reaches the ball >= 3
    cycles before us and our teammates); (2) intercept if no teammate can kick the ball and
    (self_min <= 3 or (self_min <= mate_min and self_min < opp_min + 3)); (3) else go_to(home,
    max(1, 0.1 ball distance), power) and face the ball when there.

    ``home_world`` (world metres) and ``power`` default to the formation position and the normal
    dash power of ``npc.py`` (spec 7.2)."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    self_min, mate_min, opp_min = team_reach(ctx, i)
    prob, tdir = tackle_choice(ctx, i)
    needed = opponent_kickable(ctx, i) | ball_to_own_goal(fr, pp.ball_decay) | (opp_min + 3 <= jnp.minimum(self_min, mate_min))
    do_tackle = (prob >= tackle_prob) & needed & ~ctx.kickable[i]
    same = (ctx.side == ctx.side[i]) & (jnp.arange(ctx.num_players) != i) & ctx.world.enabled
    mate_kick = jnp.any(same & ctx.kickable)
    do_icpt = ~mate_kick & ((self_min <= 3) | ((self_min <= mate_min) & (self_min < opp_min + 3)))
    icpt = intercept(ctx, i)
    if home_world is None or power is None:
        h, pw = home_and_power(ctx, i)
        home_world = h if home_world is None else home_world
        power = pw if power is None else power
    home = jnp.asarray(home_world, p.dtype) * fr.sign
    thr = jnp.maximum(1.0, 0.1 * ctx.ball_dist[i])
    g = go_to(ctx, i, home, thr, power)
    face_ang = wrap_angle(vec_angle(fr.ball_pos - (p + v)) - body)
    face = turn_cmd(ctx, i, face_ang, jnp.abs(face_ang) >= deg2rad(1.0))
    pos_cmd = select(g.ok, g, face)
    out = first_of([(do_tackle, cmd_tackle(tdir, True)), (do_icpt, icpt)], pos_cmd)
    return with_ok(out, out.ok | ctx.world.coll_post[i])
