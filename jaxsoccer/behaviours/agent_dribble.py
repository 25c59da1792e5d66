"""The agent's high-level DRIBBLE as HFO's ``Agent::doDribble`` executes it (hfo.md 4.3).

HFO runs the preprocess (which may shoot) and then always the chain action restricted to short
dribbles, whose command replaces the preprocess's: the agent's DRIBBLE never shoots. With the ball:
turn towards the forward direction when facing backwards (``doTurnToForward``); else the best short
dribble if it improves the field evaluation of the current state, else hold the ball
(``Body_HoldBall``). A dribble leaves a queued intention (the remaining turns and dashes, kept in
the agent's memory row of ``EnvState.npc_memory``), which the next cycle's DRIBBLE (or REORIENT)
continues while the ball is not kickable (``IntentionNormalDribble``); any other action, or a
cycle without it, drops the intention as HFO's intention queue does.

The intention is a (4,) row: remaining turns, remaining dashes, target x, y (world metres)."""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.behaviours.context import cmd_dash, cmd_none, first_of, own_state, select, team_sets, with_ok
from jaxsoccer.behaviours.dribbling import dribble_search
from jaxsoccer.behaviours.evaluation import field_eval
from jaxsoccer.behaviours.holding import FACE_POINT_X, hold_ball
from jaxsoccer.behaviours.kicking import kick_accel_cmd
from jaxsoccer.behaviours.movement import turn_cmd, turn_to_point
from jaxsoccer.sim import field
from jaxsoccer.sim.vecmath import deg2rad, polar, rotate, safe_atan2, safe_norm, vec_angle, wrap_angle

INTENT_WIDTH = 4
FORWARD_POINT_X = 42.0  # doTurnToForward's face point (42, y / 2)
FORWARD_ANGLE = 110.0  # ... used when the body is this far (degrees) from the direction to (42, 0)
FORWARD_OPP_DIST = 4.0  # ... and no opponent is this close


def _no_intent(dt):
    return jnp.zeros((INTENT_WIDTH,), dt)


def _per_player(ctx, x, i):
    return jnp.broadcast_to(jnp.asarray(x), (ctx.num_players,))[i]


def continue_dribble(ctx, i, intent, side=None):
    """(command, new intent) of a queued dribble intention without the ball
    (``IntentionNormalDribble``): dropped when empty, when another player can kick the ball, when
    player and ball reached the target, when the ball leaves the pitch next cycle or when an
    opponent threatens it (the goalie near the ball in its penalty area, or the opponent nearest
    to the player within reach of the ball); else the next turn (stopping when already facing the
    target within max(15 deg, atan(0.5 / distance))) or the next full-power dash (stopping when the
    ball would then not stay in front within the kickable area)."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    turns, dashes = intent[0], intent[1]
    tgt = intent[2:4] * fr.sign
    b, vb = fr.ball_pos, fr.ball_vel
    ball_next = b + vb
    others = (jnp.arange(ctx.num_players) != i) & ctx.world.enabled
    _, _, oi, ov = team_sets(ctx, i, side)
    reached = (safe_norm(b - tgt) < 1.0) & (safe_norm(p - tgt) < 1.0)
    leaves = (jnp.abs(ball_next[0]) > field.HALF_LENGTH - 0.5) | (jnp.abs(ball_next[1]) > field.HALF_WIDTH - 0.5)
    # checkOpponent
    opp_next = fr.pos[oi] + fr.vel[oi]
    in_pa = (ball_next[0] > field.HALF_LENGTH - field.PENALTY_AREA_LENGTH) & (jnp.abs(ball_next[1]) < field.PENALTY_AREA_HALF_WIDTH)
    goalie_near = in_pa & jnp.any(ov & ctx.goalie[oi] & (safe_norm(fr.pos[oi] - b) < pp.catchable_area_l + _per_player(ctx, pp.player_speed_max, i)))
    d_self = jnp.where(ov, safe_norm(fr.pos[oi] - p), jnp.inf)
    n = jnp.argmin(d_self)
    has_near = jnp.any(ov)  # fullstate: every opponent is seen
    kick_def = 1.085  # the server's default kickable area
    very_close = safe_norm(fr.pos[oi][n] - b) < kick_def + 0.2
    near_next = safe_norm(fr.pos[oi][n] - ball_next) < 1.05 + kick_def + 0.3
    ob = fr.body[oi][n]
    gap = ball_next - opp_next[n]
    line_d = jnp.abs(jnp.cos(ob) * gap[1] - jnp.sin(ob) * gap[0])  # distance of the ball from the opponent's body line
    threat = near_next & (line_d <= 1.2) & (safe_norm(opp_next[n] - ball_next) < 0.6 + 1.2)
    opp_cancel = goalie_near | (has_near & (very_close | threat))
    live = (turns + dashes > 0) & ~jnp.any(others & ctx.srv_kickable) & ~reached & ~leaves & ~opp_cancel
    # doTurn
    d = ctx.decay[i]
    left = turns - 1.0 + dashes
    inertia = p + v * (1.0 - d**left) / (1.0 - d)
    ang = wrap_angle(vec_angle(tgt - inertia) - body)
    margin = jnp.maximum(deg2rad(15.0), jnp.abs(safe_atan2(jnp.asarray(0.5, dt), safe_norm(tgt - inertia))))
    turn_go = jnp.abs(ang) >= margin
    # doDash
    power = jnp.asarray(pp.max_dash_power, dt)
    my_next = p + v + polar(ctx.acc[i], body)
    rel = rotate(ball_next - my_next, -body)
    dist = safe_norm(rel)
    last = dashes - 1.0 <= 0.0
    behind = jnp.abs(wrap_angle(vec_angle(ball_next - my_next) - body)) > jnp.pi / 2
    dash_go = (
        (dist >= ctx.psize[i] + pp.ball_size)
        & (jnp.abs(rel[1]) <= ctx.kick_area[i] - 0.1)
        & ~(last & (dist > ctx.kick_area[i] - 0.15))
        & ~(~last & behind & (dist > ctx.kick_area[i] - 0.2))
    )
    do_turn = live & (turns > 0) & turn_go
    do_dash = live & (turns <= 0) & (dashes > 0) & dash_go
    cmd = first_of([(do_turn, turn_cmd(ctx, i, ang, True)), (do_dash, cmd_dash(power, 0.0, True))], cmd_none(False, dt))
    after = jnp.where(do_turn, jnp.stack([turns - 1.0, dashes]), jnp.stack([turns, dashes - 1.0]))
    new = jnp.where(do_turn | do_dash, jnp.concatenate([after, intent[2:4]]), _no_intent(dt))
    return cmd, new


def dribble_agent(ctx, i, intent, side=None):
    """(command, new intent) of the agent's DRIBBLE (see the module docstring). ``intent``: the
    agent's queued intention row. ok: True with the ball (a dribble, a hold or the turn to the
    forward direction is always executed) or frozen; without it, whether the intention went on."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    b, vb = fr.ball_pos, fr.ball_vel
    _, _, oi, ov = team_sets(ctx, i, side)
    # doTurnToForward
    off = jnp.abs(wrap_angle(vec_angle(jnp.asarray([FORWARD_POINT_X, 0.0], dt) - p) - body))
    opp_near = jnp.any(ov & (safe_norm(fr.pos[oi] - p) < FORWARD_OPP_DIST))
    to_forward = (off >= deg2rad(FORWARD_ANGLE)) & ~opp_near
    face = jnp.stack([jnp.asarray(FORWARD_POINT_X, dt), 0.5 * p[1]])
    keep_r = ctx.kick_area[i] - safe_norm(v) * pp.player_rand - safe_norm(vb) * pp.ball_rand - 0.2
    stays = safe_norm((p + v) - (b + vb)) < keep_r
    # one hold (its face point: the forward one when turning forward, else its default)
    held = hold_ball(ctx, i, jnp.where(to_forward, face, jnp.asarray([FACE_POINT_X, 0.0], dt)), side)
    forward = select(stays, turn_to_point(ctx, i, face, True), held)
    # the chain action: the best short dribble if it beats the current state, else hold
    ds = dribble_search(ctx, i, side)
    k = jnp.argmax(ds.value)
    now, _ = field_eval(b[None], fr.pos[oi], ov, ctx.goalie[oi] & ov, jnp.ones((1,), bool))
    go = ds.valid[k] & (ds.value[k] > now[0])
    kick = kick_accel_cmd(ctx, i, ds.accel[k], True, fr)
    with_ball = first_of([(to_forward, forward), (go, kick)], held)
    queued = jnp.concatenate([jnp.stack([ds.turns[k], ds.dashes[k]]), ds.end[k] * fr.sign])
    ball_intent = jnp.where(go & ~to_forward, queued, _no_intent(dt))
    cont, cont_intent = dribble_without_ball(ctx, i, intent, side)
    use = ctx.kickable[i] & ~ctx.frozen[i]
    return select(use, with_ok(with_ball, True), cont), jnp.where(use, ball_intent, cont_intent)


def dribble_without_ball(ctx, i, intent, side=None):
    """(command, new intent) of :func:`dribble_agent` when player i cannot kick the ball or is
    frozen (the cheap part: no planner): frozen -> nothing (ok True); else the queued intention
    continues, if any."""
    dt = ctx.world.pos.dtype
    cont, cont_intent = continue_dribble(ctx, i, intent, side)
    frozen = ctx.frozen[i]
    return select(frozen, cmd_none(True, dt), cont), jnp.where(frozen, _no_intent(dt), cont_intent)


def reorient_agent(ctx, i, intent, side=None):
    """(command, new intent) of REORIENT with full state: frozen -> nothing (ok True); else the
    queued intention continues (``doIntention``), if any."""
    return dribble_without_ball(ctx, i, intent, side)
