"""HFO's high-level and mid-level actions as behaviours (hfo.md 4): NOOP, REORIENT, CATCH,
GO_TO_BALL, MOVE_TO, KICK_TO, DRIBBLE_TO, INTERCEPT, and MOVE with its tackle."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.behaviours.context import (
    CATCH_AIM_DEG,
    GOAL_HW,
    GOAL_X,
    PEN_HW,
    PEN_X,
    TACKLE_PROB_MOVE,
    BodyCmd,
    cmd_catch,
    cmd_none,
    cmd_tackle,
    first_of,
    own_state,
    select,
    team_sets,
    with_ok,
)
from jaxsoccer.behaviours.dribbling import dribble_to, opponent_kickable
from jaxsoccer.behaviours.formation import home_and_power
from jaxsoccer.behaviours.kicking import smart_kick
from jaxsoccer.behaviours.movement import go_to, intercept, team_reach, turn_cmd
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import deg2rad, polar, rad2deg, rotate, safe_atan2, safe_norm, safe_unit, vec_angle, wrap_angle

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


TACKLE_DIRS = np.arange(-180.0, 180.0, 10.0)  # executeV12's absolute directions (degrees)
FOUL_AREA_MARGIN = 0.5  # Bhv_BasicTackle (v14): fouls only with the ball 0.5 m outside the own penalty area


def tackle_or_foul_prob(ctx, i):
    """(success probability, foul) of agent2d's ``Bhv_BasicTackle`` in protocol version 14 (HFO's
    agents; spec 4.3): with the ball more than 0.5 m outside the own penalty area, the foul
    probability (the tackle formula with ``foul_exponent``) replaces the tackle probability when
    it is higher, and the tackle is then sent as a foul (``(tackle dir on)``; the server applies
    the foul exponent only while an opponent can kick the ball)."""
    fr = ctx.frame(i)
    pp = ctx.pp
    tackle = 1.0 - jnp.minimum(ph.tackle_fail_prob(ctx.world, pp)[i], 1.0)
    foul_p = 1.0 - jnp.minimum(ph.tackle_fail_prob(ctx.world, pp, foul=jnp.ones((ctx.num_players,), bool))[i], 1.0)
    b = fr.ball_pos
    outside = (b[0] > -PEN_X + FOUL_AREA_MARGIN) | (jnp.abs(b[1]) > PEN_HW + FOUL_AREA_MARGIN)
    foul = outside & (tackle < foul_p)
    return jnp.where(foul, foul_p, tackle), foul


def tackle_v12(ctx, i, prob=None):
    """(success probability, tackle direction relative to the body in degrees, found) of agent2d's
    ``Bhv_BasicTackle::executeV12`` (spec 4.3): over the absolute directions -180, -170, ..., 170
    the ball velocity after the tackle (its effective power falls from max_tackle_power ahead to
    max_back_tackle_power behind, times the tackle rate of the ball's angle from the body; plus 0.5
    m/cycle towards the own goal when an opponent can kick; capped at ball_speed_max); directions
    sending the ball backwards, or next to an opponent's next position (opponents within 6 m of
    the ball), are skipped; within 20 m of the opponents' goal a direction whose ray crosses the
    goal line within |y| < goal half width - 3 scores 10 more; the fastest wins. ``found`` False
    when every direction is skipped (no tackle). ``prob``: :func:`tackle_or_foul_prob`'s
    probability when the caller has it already."""
    fr, p, v, body = own_state(ctx, i)
    pp = ctx.pp
    dt = p.dtype
    prob = tackle_or_foul_prob(ctx, i)[0] if prob is None else prob
    b, vb = fr.ball_pos, fr.ball_vel
    a = jnp.asarray(np.deg2rad(TACKLE_DIRS), dt)
    rel = jnp.abs(wrap_angle(a - body))
    ball_rel = jnp.abs(wrap_angle(vec_angle(b - p) - body))
    rate = pp.tackle_power_rate * (1.0 - 0.5 * ball_rel / jnp.pi)
    eff = (pp.max_back_tackle_power + (pp.max_tackle_power - pp.max_back_tackle_power) * (1.0 - rel / jnp.pi)) * rate
    own_goal = jnp.asarray([-GOAL_X, 0.0], dt)
    push = jnp.where(opponent_kickable(ctx, i), 0.5, 0.0) * safe_unit(own_goal - b)
    vel = vb + polar(eff, a) + push  # (D, 2)
    speed = safe_norm(vel)
    smax = jnp.asarray(pp.ball_speed_max, dt)
    vel = jnp.where((speed > smax)[:, None], vel * (smax / jnp.maximum(speed, 1e-9))[:, None], vel)
    speed = jnp.minimum(speed, smax)
    forward = jnp.abs(vec_angle(vel)) <= jnp.pi / 2
    _, _, oi, ov = team_sets(ctx, i)
    near = ov & (safe_norm(fr.pos[oi] - b) <= 6.0) & (ctx.world.tackle_cycles[oi] == 0)
    opp_next = fr.pos[oi] + fr.vel[oi]
    ball_next = b + vel
    taken = jnp.any(near[None, :] & (safe_norm(ball_next[:, None, :] - opp_next[None, :, :]) < 1.085 + 0.1), -1)
    chance = safe_norm(b - jnp.asarray([GOAL_X, 0.0], dt)) < 20.0
    y_line = b[1] + vel[:, 1] * (GOAL_X - b[0]) / jnp.where(vel[:, 0] > 1e-9, vel[:, 0], 1.0)
    on_target = chance & (vel[:, 0] > 1e-9) & (jnp.abs(y_line) < GOAL_HW - 3.0)
    score = jnp.where(forward & ~taken, speed + jnp.where(on_target, 10.0, 0.0), -1.0)
    k = jnp.argmax(score)
    return prob, rad2deg(wrap_angle(a[k] - body)), score[k] >= 0.0


def ball_to_own_goal(fr, decay):
    """The free ball crosses the own goal line (x = -52.5) between the posts (+1 m)."""
    b, vb = fr.ball_pos, fr.ball_vel
    moving_in = vb[0] < -1e-6
    t = (-GOAL_X - b[0]) / jnp.where(moving_in, vb[0], -1.0)  # distance-scaled steps
    y = b[1] + vb[1] * t
    reach = (b[0] - (-GOAL_X)) <= -vb[0] / (1.0 - decay)  # enough roll to arrive
    return moving_in & reach & (jnp.abs(y) <= GOAL_HW + 1.0)


def move(ctx, i, home_world=None, power=None, tackle_prob=TACKLE_PROB_MOVE):
    """MOVE (spec 4.3/4.4; agent2d's Bhv_BasicMove, the same with or without the ball): (1) TACKLE
    (direction: :func:`tackle_v12`) if its success probability >= 0.8 and needed (an opponent can
    kick the ball, the ball is heading into the own goal, an opponent reaches the ball >= 3 cycles
    before us and our teammates, or self_min >= 5 with the ball within 10 m of the opponents' goal
    and the body facing it within 45 degrees); (2) intercept if no teammate can kick the ball and
    (self_min <= 3 or (self_min <= mate_min and self_min < opp_min + 3)); (3) else go_to(home,
    max(1, 0.1 ball distance), power) and face the ball when there.

    ``home_world`` (world metres) and ``power`` default to the formation position and the normal
    dash power of ``npc.py`` (spec 7.2)."""
    m = move_parts(ctx, i, home_world, power, tackle_prob)
    out = first_of([(m.do_tackle, m.tackle), (m.do_intercept, m.intercept)], m.position)
    return with_ok(out, out.ok | ctx.world.coll_post[i])


class MoveParts(NamedTuple):
    """The pieces of :func:`move` (agent2d's Bhv_BasicMove) before it picks one: its conditions
    and the command of each branch (``behaviours.defence_module`` names them as decisions)."""

    needed: jax.Array  # the tackle rule's situation (an opponent on the ball, ...), before its probability test
    tackle_ok: jax.Array  # success probability >= the threshold and a direction found
    do_tackle: jax.Array  # needed & tackle_ok
    do_intercept: jax.Array
    arrived: jax.Array  # at the home position (go_to has nothing to do): face the ball
    tackle: BodyCmd
    intercept: BodyCmd
    position: BodyCmd  # go_to home, or face the ball when arrived
    face: BodyCmd  # turn to face the ball (ok False when facing it within 1 degree)
    power: jax.Array  # the dash power of go_to home (the normal dash power by default)


class TackleParts(NamedTuple):
    """agent2d's ``Bhv_BasicTackle``: whether its situation calls for a tackle, whether the tackle
    is good enough (probability >= the threshold and a direction found), and the command."""

    needed: jax.Array
    ok: jax.Array
    cmd: BodyCmd


def _tackle_search(ctx, i, prob, tackle_prob):
    """(direction, found) of :func:`tackle_v12` for the static slot ``i``, searched only in the
    games where the tackle can be good enough (``prob >= tackle_prob``; elsewhere (0, False)).
    Exact for every caller: below the threshold ``ok`` is False whatever the search finds, and
    callers use the command only where ``ok``. The ball is that close in a few % of games."""
    dt = ctx.world.pos.dtype
    return sparse_cond(
        prob >= tackle_prob,
        lambda x: tackle_v12(x[0], i, x[1])[1:],
        lambda x: (jnp.zeros((), dt), jnp.zeros((), bool)),
        (ctx, prob),
        chunk=8,
        dense=ctx.dense,
    )


def plan_tackles(ctx, slots, tackle_prob=TACKLE_PROB_MOVE):
    """``ctx`` with the tackle search of each static slot in ``slots`` done beforehand (through
    ``sparse_cond``, one slot at a time, so that the games axis is the one compacted), for a
    ``vmap`` over those slots: :func:`basic_tackle` with a traced slot reads it instead of
    searching densely in every game. Valid for those slots and any threshold >= ``tackle_prob``."""
    dt = ctx.world.pos.dtype
    P = ctx.num_players
    direction, found = jnp.zeros((P,), dt), jnp.zeros((P,), bool)
    for s in slots:
        d, f = _tackle_search(ctx, int(s), tackle_or_foul_prob(ctx, int(s))[0], tackle_prob)
        direction, found = direction.at[int(s)].set(d), found.at[int(s)].set(f)
    return ctx.replace(tackle_plan=(direction, found), tackle_plan_prob=float(tackle_prob))


def basic_tackle(ctx, i, tackle_prob=TACKLE_PROB_MOVE) -> TackleParts:
    """agent2d's ``Bhv_BasicTackle`` (MOVE's first step, and the goalie's chase; spec 4.3): needed
    when an opponent can kick the ball, the ball is heading into the own goal, an opponent
    reaches the ball >= 3 cycles before us and our teammates, or self_min >= 5 with the ball
    within 10 m of the opponents' goal and the body facing it within 45 degrees; the direction
    by :func:`tackle_v12`, sent as a foul where :func:`tackle_or_foul_prob` says so. The search
    runs only where the probability reaches ``tackle_prob`` for a static slot, is read from
    ``ctx.tackle_plan`` (:func:`plan_tackles`) for a traced one, else runs densely."""
    fr, p, v, body = own_state(ctx, i)
    self_min, mate_min, opp_min = team_reach(ctx, i)
    prob, foul = tackle_or_foul_prob(ctx, i)
    planned = ctx.tackle_plan is not None and isinstance(tackle_prob, float) and tackle_prob >= ctx.tackle_plan_prob
    if isinstance(i, (int, np.integer)):
        tdir, found = _tackle_search(ctx, int(i), prob, tackle_prob)
    elif planned:
        tdir, found = ctx.tackle_plan[0][i], ctx.tackle_plan[1][i]
    else:
        _, tdir, found = tackle_v12(ctx, i, prob)
    goal = jnp.asarray([GOAL_X, 0.0], p.dtype)
    near_goal = (self_min >= 5) & (safe_norm(fr.ball_pos - goal) < 10.0) & (jnp.abs(wrap_angle(vec_angle(goal - p) - body)) < deg2rad(45.0))
    needed = opponent_kickable(ctx, i) | ball_to_own_goal(fr, ctx.pp.ball_decay) | (opp_min + 3 <= jnp.minimum(self_min, mate_min)) | near_goal
    return TackleParts(needed, (prob >= tackle_prob) & found, cmd_tackle(tdir, True, foul))


def move_parts(ctx, i, home_world=None, power=None, tackle_prob=TACKLE_PROB_MOVE) -> MoveParts:
    """:func:`move`'s conditions and branch commands (see :class:`MoveParts`)."""
    fr, p, v, body = own_state(ctx, i)
    self_min, mate_min, opp_min = team_reach(ctx, i)
    tk = basic_tackle(ctx, i, tackle_prob)
    needed, tackle_ok = tk.needed, tk.ok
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
    return MoveParts(needed, tackle_ok, needed & tackle_ok, do_icpt, ~g.ok, tk.cmd, icpt, pos_cmd, face, jnp.asarray(power, p.dtype))
