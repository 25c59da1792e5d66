"""Scripted (NPC) players of HFO, written from spec hfo.md section 7 with :mod:`jaxsoccer.behaviours`.

Entry point::

    commands, memory = npc_commands(state, params, layout, offense_style, defense_style, key)

``commands`` is a :class:`physics.Commands` for all P slots (controlled agents get NONE),
``memory`` the new ``EnvState.npc_memory`` (P, 8): columns 0-2 the pending kick of a multi-kick
plan (first ball speed, target x, y in world metres; speed 0 = none), released next cycle with one
kick (spec 7.1 step 3, "continue the intention"; after the first kick of a three-kick plan this
releases a kick early); column 3 agent2d's stamina recovery-mode flag; columns 4-7 the controlled
agents' queued intentions (written by the env) and, in the rows of agent2d-style scripted
players, the pass they heard (``behaviours.receiving``: the agents' PASS and agent2d's chain
passes announce their receive point to the receiver, which runs to it for up to six cycles). ``key`` is split once: one ``jax.random.uniform`` draw per cycle for the whole
team (the random styles).

Styles (``EnvConfig.offense_team`` / ``defense_team``; a tuple or a comma-separated string gives one
style per scripted player of that team, in slot order, so teammate types can be mixed):

* ``agent2d`` — spec 7.1-7.3. Field players: frozen -> wait; with the ball (kickable, nearest
  offense player to it): a safe shot within 30 m -> shoot; an opponent also kicking -> hard kick
  at goal; else the best of the action-chain candidates (strict passes, short dribbles, self
  passes) by the field evaluation E; else the "basic offensive kick" fallback. Without the ball:
  MOVE (tackle / intercept / formation home with the normal dash power). Defenders: MOVE with the
  defense formation (they would hold the ball, but in HFO that is a capture; a defender that can
  kick traps the ball). Goalie: section 7.3.
* ``handcoded`` — spec 7.4. Offense: HFO's ``high_level_custom_agent`` rule (SHOOT when the goal
  is within 48.9 m and its opening exceeds 22.7 deg; PASS by its teammate rule; else DRIBBLE;
  MOVE without the ball). Defense: HFO's ``hand_coded_defense_agent.py`` branch by branch (see
  :func:`handcoded_defender`) with the agent2d goalie (the script needs an NPC goalie).
* ``random`` — the random high-level offense of 7.4 (kickable: SHOOT or DRIBBLE, p = 1/2; else
  MOVE); for the defense HFO's ``do_random_defense_action`` (kickable: MOVE; else
  REDUCE_ANGLE_TO_GOAL with p = 1/4, MOVE with 3/4), with the agent2d goalie.
* ``passive`` — no command at all (stands still; useful for tests).

Cost structure: the cheap per-player behaviours (MOVE, goalie, defenders) are vectorised over the
slots of each style with ``vmap``; the expensive on-ball planners (shot, passes, dribbles, self
passes) run for ONE player per game — the offense player nearest to the ball when it is a scripted
player and can kick — and its command is scattered back.
"""

from __future__ import annotations

from typing import Sequence, Tuple, Union

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import behaviours as sk
from jaxsoccer import physics as ph
from jaxsoccer.behaviours import defence_module as dm
from jaxsoccer.behaviours.goalkeeper import goalie
from jaxsoccer.game import shot_gate
from jaxsoccer.game.defence_decisions import defender_features
from jaxsoccer.sim import field
from jaxsoccer.sim import geometry as geo
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import deg2rad, polar, safe_norm, vec_angle, wrap_angle

STYLES = ("agent2d", "handcoded", "random", "passive")


# hand-coded defense constants (spec 7.4; normalised feature units)
HC_KICK_DIST = 1.504052352
HC_TACKLE_DIST = 1.613456553
HC_LOW_KICK_DIST = 25.0 / 52.5
HC_OPEN_AREA_X = 0.747311440447


def _styles(style: Union[str, Sequence[str]], n: int, team: str) -> Tuple[str, ...]:
    if isinstance(style, str):
        parts = [s.strip() for s in style.split(",")] if "," in style else [style]
    else:
        parts = list(style)
    for s in parts:
        if s not in STYLES:
            raise ValueError(f"{team} NPC style {s!r} is not known; choose one of {', '.join(map(repr, STYLES))}")
    if len(parts) == 1:
        return tuple(parts) * n
    if len(parts) != n:
        raise ValueError(f"{team} NPC styles {tuple(parts)!r}: need 1 or {n} entries (one per scripted {team} player)")
    return tuple(parts)


# ------------------------------------------------------------------------------------ field players


def trap(ctx, i):
    """A defender that can kick stops the ball (keeps it: two touches capture)."""
    fr = ctx.frame(i)
    _, amax = sk.kick_rate(ctx, i, fr)
    a = -fr.ball_vel
    a = a * jnp.minimum(1.0, amax / jnp.maximum(safe_norm(a), 1e-6))
    return sk.kick_accel_cmd(ctx, i, a, True, fr)


def agent2d_defender(ctx, i):
    return sk.select(ctx.kickable[i], trap(ctx, i), sk.move(ctx, i))


def agent2d_defender_module(ctx, i, override=None):
    """:func:`agent2d_defender` through the explicit decision module (``behaviours.defence_module``):
    (command, block 1, block 2), the decisions the expert took (-1 where the module did not run:
    the defender can kick the ball, or is frozen). ``override(b1, b2) -> (b1, b2)``: a deployed
    module replacing the expert's decisions. With no override the command is
    :func:`agent2d_defender`'s, bit for bit."""
    cmd, b1, b2 = dm.decide_and_execute(ctx, i, override)
    runs = ~ctx.kickable[i] & ~ctx.frozen[i]
    return sk.select(ctx.kickable[i], trap(ctx, i), cmd), jnp.where(runs, b1, -1), jnp.where(runs, b2, -1)


def _nearest_opp(ctx, i, fr, side):
    _, _, oi, ov = sk.team_sets(ctx, i, side)
    d = jnp.where(ov, safe_norm(fr.pos[oi] - fr.pos[i]), jnp.inf)
    return jnp.min(d), oi, ov


def _sector_free(fr, p, oi, ov, direction, radius, half_angle):
    rel = fr.pos[oi] - p
    d = safe_norm(rel)
    a = jnp.abs(wrap_angle(vec_angle(rel) - direction))
    return ~jnp.any(ov & (d < radius) & (a <= half_angle))


def basic_offensive_kick(ctx, i, ps: sk.PassSet, side=1):
    """Spec 7.1 step 4 fallback when the chain finds nothing: a forward pass with no opponent within
    4 m of the receive point (or any pass with an opponent within 7 m); else a 5 m dribble along the
    body (nearest opponent 3.3-5 m, facing forward, no opponent 10 m / +-30 deg ahead); else a
    dribble towards (50, +-clip(|y|, 20, 27)) (y +-10 beyond x = 35), fast (5 dashes) with no
    opponent within 15 m / +-30 deg of that direction, else slow (2); else hold the ball.
    Returns (command, intent)."""
    use_pass, pt_world, speed, other = _basic_offensive_plan(ctx, i, ps, side)
    pass_cmd, two = sk.smart_kick_info(ctx, i, pt_world, speed, 0.96 * speed, 3)
    intent = sk.kick_intent(two, pt_world, speed)
    return sk.select(use_pass, pass_cmd, other), jnp.where(use_pass, intent, 0.0)


def _basic_offensive_plan(ctx, i, ps: sk.PassSet, side=1):
    """:func:`basic_offensive_kick` up to its pass kick: (passes, receive point (world), first
    speed, the dribble command used when it does not pass)."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    p, body = fr.pos[i], fr.body[i]
    nearest, oi, ov = _nearest_opp(ctx, i, fr, side)
    direct_pt = ps.point[:, 0, :]
    fwd_val = jnp.where(ps.forward_free, ps.value[:, 0], -jnp.inf)
    any_val = jnp.where(ps.direct_ok, ps.value[:, 0], -jnp.inf)
    use_fwd = jnp.any(ps.forward_free)
    use_any = jnp.any(ps.direct_ok) & (nearest < 7.0)
    r = jnp.where(use_fwd, jnp.argmax(fwd_val), jnp.argmax(any_val))
    body_ok = (nearest >= 3.3) & (nearest <= 5.0) & (jnp.abs(body) < deg2rad(70.0)) & _sector_free(fr, p, oi, ov, body, 10.0, deg2rad(30.0))
    body_drib = sk.dribble_to(ctx, i, p + polar(jnp.asarray(5.0, dt), body), 1.0, ctx.pp.max_dash_power, 2)
    sgn = jnp.where(p[1] >= 0, 1.0, -1.0)
    ty = jnp.where(p[0] > 35.0, 10.0, jnp.clip(jnp.abs(p[1]), 20.0, 27.0)) * sgn
    tgt = jnp.stack([jnp.asarray(50.0, dt), ty])
    fast = _sector_free(fr, p, oi, ov, vec_angle(tgt - p), 15.0, deg2rad(30.0))
    drib_fast = sk.dribble_to(ctx, i, tgt, 1.0, ctx.pp.max_dash_power, 5)
    drib_slow = sk.dribble_to(ctx, i, tgt, 1.0, ctx.pp.max_dash_power, 2)
    other = sk.first_of([(body_ok, body_drib), (fast, drib_fast)], drib_slow)
    return use_fwd | use_any, direct_pt[r] * fr.sign, ps.speed[r, 0], other


def agent2d_onball(ctx, i, side=1):
    """Spec 7.1 steps 2-4 for the player on the ball (one per game): (command, intent)."""
    return _agent2d_onball(ctx, i, side)[:2]


def _shot_plan_in_range(ctx, i, side=1):
    """``sk.shot_plan`` where the ball is within agent2d's shooting distance of the goal centre
    (the only place the on-ball player uses it), a plan with nothing found elsewhere: the course
    search runs only for those games."""
    dt = ctx.world.pos.dtype
    dist = safe_norm(ctx.frame(i).ball_pos - jnp.asarray([sk.GOAL_X, 0.0], dt))

    def none(c):
        z = jnp.zeros((), dt)
        return sk.ShotPlan(found=jnp.zeros((), bool), target=jnp.zeros((2,), dt), speed=z, score=z - 1.0, one_kick=jnp.zeros((), bool), dist=z + jnp.inf)

    near = dist <= sk.NPC_SHOOT_DIST
    # chunks of 8 inside the on-ball planner's own; a static slot stays static (the branch closes
    # over it), a traced one is passed in
    if isinstance(i, (int, np.integer)):
        return sparse_cond(near, lambda c: sk.shot_plan(c, int(i), side), none, ctx, chunk=8, dense=ctx.dense)
    return sparse_cond(near, lambda x: sk.shot_plan(x[0], x[1], side), lambda x: none(x[0]), (ctx, i), chunk=8, dense=ctx.dense)


def _agent2d_onball(ctx, i, side=1, gate=None):
    """(command, intent, shoots, said): :func:`agent2d_onball`, whether it takes a safe shot, and
    the pass message of a chain pass (receiver slot or -1, receive point x, y world; agent2d's
    ``Bhv_PassKickFindReceiver::doSayPass``; said with the pass's first kick). ``gate``: a
    shot-gate hook (``game.shot_gate``) with ``ctx.params.shot_gate_params``: the planned shot is
    taken only where it rates it >= 0.5."""
    fr = ctx.frame(i)
    plan = _shot_plan_in_range(ctx, i, side)
    shoot_now = plan.found & (plan.dist <= sk.NPC_SHOOT_DIST)
    if gate is not None and ctx.goalie_slot >= 0:
        g = ctx.goalie_slot
        feats = shot_gate.shot_features(fr.pos[i], fr.body[i], fr.pos[g], fr.ball_pos, plan.target)
        shoot_now = shoot_now & (gate(ctx.params.shot_gate_params, feats) >= shot_gate.THRESHOLD)
    hard = sk.opponent_kickable(ctx, i)
    hard_cmd = sk.hard_kick_at_goal(ctx, i)
    ps, kp, pass_found = sk.best_pass(ctx, i, side)
    ds = sk.dribble_search(ctx, i, side)
    sp = sk.self_pass_search(ctx, i, side)
    kd = jnp.argmax(ds.value)
    ks = jnp.argmax(sp.value)
    vals = jnp.stack([jnp.where(pass_found, ps.value.reshape(-1)[kp], -jnp.inf), ds.value[kd], sp.value[ks]])
    best = jnp.argmax(vals)
    chain_ok = jnp.isfinite(vals[best])
    ppt = ps.point.reshape(-1, 2)[kp]
    pspd = ps.speed.reshape(-1)[kp]
    fb_pass, fb_pt, fb_speed, fb_other = _basic_offensive_plan(ctx, i, ps, side)
    # at most one of the shot, the chain's pass and the fallback pass is kicked: one smart_kick
    # (three-kick sequences) for whichever it is, not one for each
    kick_pt = jnp.where(shoot_now, plan.target * fr.sign, jnp.where(chain_ok, ppt * fr.sign, fb_pt))
    kick_speed = jnp.where(shoot_now, plan.speed, jnp.where(chain_ok, pspd, fb_speed))
    kick_thr = jnp.where(shoot_now, 0.99 * plan.speed, jnp.where(chain_ok, 0.96 * pspd, 0.96 * fb_speed))
    kick_cmd, two = sk.smart_kick_info(ctx, i, kick_pt, kick_speed, kick_thr, 3)
    kick_intent = sk.kick_intent(two, kick_pt, kick_speed)
    drib_cmd = sk.kick_accel_cmd(ctx, i, ds.accel[kd], True, fr)
    sp_cmd = sk.kick_accel_cmd(ctx, i, sp.accel[ks], True, fr)
    chain = sk.first_of([(best == 0, kick_cmd), (best == 1, drib_cmd)], sp_cmd)
    fallback = sk.select(fb_pass, kick_cmd, fb_other)
    conds = [ctx.frozen[i], shoot_now, hard, chain_ok]
    cmd = sk.first_of(list(zip(conds, [sk.cmd_none(True, fr.pos.dtype), kick_cmd, hard_cmd, chain])), fallback)
    zero = jnp.zeros((3,), fr.pos.dtype)
    kicks = shoot_now | jnp.where(chain_ok, best == 0, fb_pass)
    intent = jnp.where(ctx.frozen[i] | (~shoot_now & hard) | ~kicks, zero, kick_intent)
    passes = ~ctx.frozen[i] & ~shoot_now & ~hard & chain_ok & (best == 0)
    receiver = ps.receiver[kp // ps.point.shape[1]]
    said = jnp.concatenate([jnp.where(passes, receiver, -1).astype(zero.dtype)[None], (ppt * fr.sign).astype(zero.dtype)])
    return cmd, intent, shoot_now & ~ctx.frozen[i], said


def handcoded_onball(ctx, i, side=1):
    """HFO's high_level_custom_agent with the ball (spec 7.4): SHOOT if Dn(goal distance) < 0.1367
    and OAn(goal opening) > -0.7474; else PASS to the first teammate (nearest first) whose goal
    opening is at least ours, whose nearest opponent is >= 0.04 m away (Dn >= -0.99905) and whose
    pass opening OAn is >= 0.4641 (the pass opening is at most pi/2, i.e. OAn <= 0, so in HFO
    this agent never passes; kept as written); else DRIBBLE."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    p = fr.pos[i]
    mi, mv, oi, ov = sk.team_sets(ctx, i, side)
    goal = jnp.asarray([sk.GOAL_X, 0.0], dt)
    dn = 2.0 * jnp.minimum(safe_norm(goal - p), field.MAX_HFO_DIST) / field.MAX_HFO_DIST - 1.0
    oan = lambda a: 2.0 * jnp.clip(a, 0.0, jnp.pi) / jnp.pi - 1.0
    own_open = oan(geo.goal_open(p, fr.pos[oi], ov))
    shoot_c = (dn < 0.1367) & (own_open > -0.7474)
    mp = fr.pos[mi]
    m_open = oan(geo.goal_open(mp, jnp.broadcast_to(fr.pos[oi], (mi.shape[0],) + fr.pos[oi].shape), jnp.broadcast_to(ov, (mi.shape[0],) + ov.shape)))
    m_opp = geo.nearest_dist(mp, jnp.broadcast_to(fr.pos[oi], (mi.shape[0],) + fr.pos[oi].shape), jnp.broadcast_to(ov, (mi.shape[0],) + ov.shape))
    m_dn = 2.0 * jnp.minimum(m_opp, field.MAX_HFO_DIST) / field.MAX_HFO_DIST - 1.0
    p_open = oan(geo.pass_open(p, mp, jnp.broadcast_to(fr.pos[oi], (mi.shape[0],) + fr.pos[oi].shape), jnp.broadcast_to(ov, (mi.shape[0],) + ov.shape)))
    good = mv & (m_open >= own_open) & (m_dn >= -0.99905) & (p_open >= 0.4641)
    dist = jnp.where(good, safe_norm(mp - p), jnp.inf)
    mate = mi[jnp.argmin(dist)]
    shot, s_int = sk.shoot_info(ctx, i, side)
    drib = _hfo_dribble(ctx, i, side)
    cmd = sk.first_of([(shoot_c, shot), (jnp.any(good), sk.pass_to(ctx, i, mate, side))], drib)
    return cmd, jnp.where(shoot_c, s_int, 0.0)


def _hfo_dribble(ctx, i, side):
    """An HFO agent's DRIBBLE (these styles are HFO example agents): never a shot (hfo.md 4.3)."""
    return sk.dribble_agent(ctx, i, jnp.zeros((sk.INTENT_WIDTH,), ctx.world.pos.dtype), side)[0]


def random_onball(ctx, i, u, side=1):
    """The random high-level offense with the ball (spec 7.4): SHOOT or DRIBBLE, p = 1/2."""
    shot, s_int = sk.shoot_info(ctx, i, side)
    return sk.select(u < 0.5, shot, _hfo_dribble(ctx, i, side)), jnp.where(u < 0.5, s_int, 0.0)


def _feature_xy(ctx, i, pts):
    """HFO's high-level position features (hfo.md 3: Xn, Yn, clipped) of own-frame points ``pts``
    as player i's team sees them."""
    lo = jnp.where(ctx.side[i] > 0, -0.1 * field.HALF_LENGTH, -1.1 * field.HALF_LENGTH)
    xn = 2.0 * (jnp.clip(pts[..., 0], lo, lo + 1.2 * field.HALF_LENGTH) - lo) / (1.2 * field.HALF_LENGTH) - 1.0
    yw = 1.1 * field.HALF_WIDTH
    yn = jnp.clip(pts[..., 1], -yw, yw) / yw
    return jnp.stack([xn, yn], -1)


def _dn(a, b):
    """hand_coded_defense_agent's scaled distance of feature points: sqrt(dx^2 + (68/52.5 dy)^2)."""
    d = a - b
    return jnp.sqrt(d[..., 0] ** 2 + (68.0 / 52.5 * d[..., 1]) ** 2)


def handcoded_defender(ctx, i):
    """HFO's ``example/hand_coded_defense_agent.py`` (``do_defense_action``), branch by branch, on
    the high-level features it reads (own frame, normalised, clipped; hfo.md 3). The script's
    goal point is GOAL_POS = (0.9, 0) in those features, which for a defender is 2 m beyond the
    halfway line, not the goal it defends, and its open area (Xn >= 0.747) is the 3 m before the
    halfway line; we keep both as HFO runs them. Opponents are sorted by scaled distance to the
    ball (the "ball opponent") and to GOAL_POS (the "goal opponent"); the previous ball position
    is the current one less its velocity over the decay. The REORIENT branch for invalid (-2)
    features never fires with full state and is left out."""
    fr = ctx.frame(i)
    dt = fr.pos.dtype
    w = ctx.world
    feat = lambda pts: _feature_xy(ctx, i, pts)
    a = feat(fr.pos[i])
    b = feat(fr.ball_pos)
    old_b = feat(fr.ball_pos - fr.ball_vel / ctx.pp.ball_decay)
    goal = jnp.asarray([0.9, 0.0], dt)
    opp_xy = feat(fr.pos)
    opps = (ctx.side != ctx.side[i]) & w.enabled
    d_ball = jnp.where(opps, _dn(b, opp_xy), jnp.inf)
    d_goal = jnp.where(opps, _dn(goal, opp_xy), jnp.inf)
    ob = jnp.argmin(d_ball)  # the ball opponent (nearest the ball)
    og = jnp.argmin(d_goal)  # the goal opponent (nearest GOAL_POS)
    ob_d = d_ball[ob]
    b_goal = _dn(b, goal)
    toward = b_goal < jnp.minimum(HC_KICK_DIST, _dn(old_b, goal))
    nearer_goal = b_goal < jnp.minimum(HC_KICK_DIST, _dn(a, goal))
    toward = toward & ~(ob_d < HC_LOW_KICK_DIST) & ~(d_goal[og] < b_goal)
    tackleable = (_dn(a, opp_xy[ob]) < HC_TACKLE_DIST) & (ob_d < HC_LOW_KICK_DIST)
    a_ball = _dn(a, b)
    is_open = lambda j: opp_xy[j, 0] >= HC_OPEN_AREA_X

    move = sk.move(ctx, i)
    reduce = sk.reduce_angle_to_goal(ctx, i)
    intercept = sk.intercept_behaviour(ctx, i)
    to_ball = sk.go_to_ball(ctx, i)
    mark = sk.mark_player(ctx, i, og)
    chase = sk.first_of([(nearer_goal, reduce), (toward, intercept)], to_ball)

    kickable_branch = sk.first_of([(tackleable, move), (nearer_goal, reduce), (toward, intercept)], to_ball)
    both_open = is_open(ob) & is_open(og)
    two_opps = sk.first_of(
        [
            (both_open & (ob_d < HC_LOW_KICK_DIST), mark),
            (both_open & (a_ball < ob_d), chase),
            (both_open, reduce),
            (ob_d >= HC_KICK_DIST, sk.select(a_ball < ob_d, chase, reduce)),
            (tackleable & ~is_open(ob), move),
            (ob_d < HC_LOW_KICK_DIST, mark),
        ],
        reduce,
    )
    open_one = sk.first_of([(ob_d < HC_KICK_DIST, reduce), (a_ball < HC_KICK_DIST, chase), (tackleable, move)], reduce)
    closed_one = sk.first_of([(ob_d >= jnp.maximum(HC_KICK_DIST, a_ball), chase), (ob_d >= HC_KICK_DIST, reduce), (tackleable, move)], reduce)
    one_opp = sk.select(is_open(ob), open_one, closed_one)
    no_opp = sk.first_of([(toward & nearer_goal, reduce), (toward, intercept)], move)
    return sk.first_of(
        [
            (~jnp.any(opps), no_opp),
            (ctx.kickable[i], kickable_branch),
            (og != ob, two_opps),
        ],
        one_opp,
    )


def random_defender(ctx, i, u):
    """HFO's ``do_random_defense_action`` (``hand_coded_defense_agent.py``): MOVE when the ball is
    kickable, else REDUCE_ANGLE_TO_GOAL with probability 1/4 and MOVE with 3/4."""
    return sk.select(~ctx.kickable[i] & (u < 0.25), sk.reduce_angle_to_goal(ctx, i), sk.move(ctx, i))


# ------------------------------------------------------------------------------------ entry point


def _vmap_cmd(fn, ctx, slots):
    """``fn(ctx, i)`` of every slot, stacked. One slot is called with its static index (static
    team views, and the games axis is the one a ``sparse_cond`` inside compacts); several are
    vmapped, with their tackle searches done beforehand slot by slot (``plan_tackles``: under the
    vmap over slots they would run densely in every game)."""
    if len(slots) == 1:
        return jax.tree.map(lambda a: a[None], fn(ctx, int(slots[0])))
    planned = sk.plan_tackles(ctx, slots)
    return jax.vmap(lambda i: fn(planned, i))(jnp.asarray(np.array(slots, np.int32)))


def onball_slot(ctx):
    """(slot, flag): the offense player nearest to the ball and whether it is a scripted player
    that can kick (HFO's 1.03 m test) and not frozen."""
    off = np.array(ctx.offense_slots, np.int32)
    d = jnp.where(ctx.world.enabled[off], ctx.ball_dist[off], jnp.inf)
    s = jnp.asarray(off)[jnp.argmin(d)]
    return s, ctx.npc[s] & ctx.kickable[s]


def npc_commands(
    state,
    params,
    layout,
    offense_style="agent2d",
    defense_style="agent2d",
    key=None,
    *,
    dense: bool = False,
    ctx=None,
    module=None,
    decisions: bool = False,
    gate=None,
):
    """Body commands of every scripted player for one cycle (see the module docstring).

    Returns (physics.Commands over all P slots, NONE for the controlled agents; new npc_memory
    (P, 8); the agents' rows get their intentions in the env). ``key``: a jax.random key (the random styles draw from it); None = all draws 0.5.
    ``dense=True`` computes the on-ball planners in every game instead of only where a scripted
    player has the ball (same result; for reverse-mode autodiff through the step). ``ctx``: the
    cycle's SkillContext if the caller built it already (None: built from ``state``). ``module``:
    a defense-module hook (``game.hooks``) deciding for the agent2d field defenders, with
    ``params.defense_module_params``. ``decisions=True`` also returns the (P, 2) int32 block-1 /
    block-2 decisions of the expert module in every agent2d field defender's row (-1 elsewhere and
    where the module did not run). ``gate``: a shot-gate hook (``game.shot_gate``) for the agent2d
    attacker's planned shots, with ``params.shot_gate_params``.
    """

    world = state.world
    dt = world.pos.dtype
    P = layout.num_players
    ctx = sk.SkillContext.create(world, params, layout, state.npc_memory, dense=dense) if ctx is None else ctx
    off_npc = [s for s in layout.offense_slots if not layout.is_agent[s]]
    def_npc = [s for s in layout.defense_slots if not layout.is_agent[s]]
    off_st = dict(zip(off_npc, _styles(offense_style, max(len(off_npc), 1), "offense")))
    def_st = dict(zip(def_npc, _styles(defense_style, max(len(def_npc), 1), "defense")))
    u = jax.random.uniform(key, (P,), dt) if key is not None else jnp.full((P,), 0.5, dt)

    kind = jnp.zeros((P,), jnp.int32)
    power = jnp.zeros((P,), dt)
    angle = jnp.zeros((P,), dt)

    def put(slots, cmds, kind, power, angle):
        idx = jnp.asarray(np.array(slots, np.int32))
        return kind.at[idx].set(cmds.kind), power.at[idx].set(cmds.power), angle.at[idx].set(cmds.angle)

    # off-ball offense: MOVE for every non-passive style; agent2d's players first receive a pass
    # they heard (behaviours.receiving)
    movers = [s for s in off_npc if off_st[s] != "passive"]
    recv_rows = []
    if movers:
        c = _vmap_cmd(sk.move, ctx, movers)
        kind, power, angle = put(movers, c, kind, power, angle)
    receivers = [s for s in movers if off_st[s] == "agent2d"]
    if receivers:
        ridx = jnp.asarray(np.array(receivers, np.int32))
        rc, ractive, rrows = jax.vmap(lambda i: sk.receive_pass(ctx, i, ctx.memory[i, sk.RECEIVE_COLUMNS]))(ridx)
        kind = kind.at[ridx].set(jnp.where(ractive, rc.kind, kind[ridx]))
        power = power.at[ridx].set(jnp.where(ractive, rc.power, power[ridx]))
        angle = angle.at[ridx].set(jnp.where(ractive, rc.angle, angle[ridx]))
        recv_rows = [(ridx, rrows)]
    # the offense player on the ball (one per game)
    onb_styles = sorted({off_st[s] for s in movers})
    if onb_styles:
        i_star, on = onball_slot(ctx)
        style_ok = jnp.asarray(np.array([s in off_st and off_st[s] != "passive" for s in range(P)]))[i_star]
        use = on & style_ok
        # a numpy constant: the branch below runs under custom_vmap and may not close over arrays of the trace
        sid_np = np.array([onb_styles.index(off_st[s]) if s in off_st and off_st[s] in onb_styles else 0 for s in range(P)], np.int32)

        def onball(x):
            c, i_s, uu = x
            no_shot = jnp.asarray(False)
            silent = jnp.asarray([-1.0, 0.0, 0.0], dt)
            by_style = {
                "agent2d": lambda: _agent2d_onball(c, i_s, 1, gate),
                "handcoded": lambda: handcoded_onball(c, i_s, 1) + (no_shot, silent),
                "random": lambda: random_onball(c, i_s, uu[i_s], 1) + (no_shot, silent),
            }
            outs = [by_style[st]() for st in onb_styles]
            if len(outs) == 1:
                oc, intent, safe_shot, said = outs[0]
            else:
                sid = jnp.asarray(sid_np)[i_s]
                oc = sk.first_of([(sid == j, o[0]) for j, o in enumerate(outs[:-1])], outs[-1][0])
                intent, safe_shot, said = outs[-1][1:]
                for j in range(len(outs) - 2, -1, -1):
                    intent = jnp.where(sid == j, outs[j][1], intent)
                    safe_shot = jnp.where(sid == j, outs[j][2], safe_shot)
                    said = jnp.where(sid == j, outs[j][3], said)
            # a pending second kick (spec 7.1 step 3: continue the intention) wins over re-planning,
            # but not over a safe shot: agent2d's preprocess checks the shot before the intention
            pend_speed = c.memory[i_s, 0]
            pending = (pend_speed > 0) & ~c.frozen[i_s] & ~safe_shot
            cont = sk.smart_kick(c, i_s, c.memory[i_s, 1:3], pend_speed, 0.9 * pend_speed, 1)
            oc = sk.select(pending, cont, oc)
            intent = jnp.where(pending, 0.0, intent)
            said = jnp.where(pending, silent, said)
            return oc, intent, said

        x = (ctx, i_star, u)
        shapes = jax.eval_shape(onball, x)

        def idle(x):
            return jax.tree.map(lambda sd: jnp.zeros(sd.shape, sd.dtype), shapes)

        # the on-ball planners (shot, passes, dribbles) run only in the games that have a scripted
        # offense player on the ball (sparse_cond: exact, cost proportional to those games)
        oc, intent, said = sparse_cond(use, onball, idle, x, dense=dense)
        kind = jnp.where(use, kind.at[i_star].set(oc.kind), kind)
        power = jnp.where(use, power.at[i_star].set(oc.power), power)
        angle = jnp.where(use, angle.at[i_star].set(oc.angle), angle)
        new_intent = jnp.where(use, intent, 0.0)
        said = jnp.where(use, said, said.at[0].set(-1.0))
    # defense
    groups = {}
    for s in def_npc:
        st = def_st[s]
        role = "goalie" if layout.goalie[s] else "field"
        if st == "passive":
            continue
        groups.setdefault((st, role), []).append(s)
    decided = jnp.full((P, 2), -1, jnp.int32)
    for (st, role), slots in groups.items():
        if role == "field" and st == "agent2d":
            if module is None:
                override = lambda i: None
            else:
                mp = params.defense_module_params
                override = lambda i: lambda b1, b2: module(mp, defender_features(ctx.world, layout, i), b1, b2)
            c, b1, b2 = _vmap_cmd(lambda c, i: agent2d_defender_module(c, i, override(i)), ctx, slots)
            kind, power, angle = put(slots, c, kind, power, angle)
            decided = decided.at[jnp.asarray(np.array(slots, np.int32))].set(jnp.stack([b1, b2], -1))
            continue
        if role == "goalie":
            fn = goalie
        elif st == "handcoded":
            fn = handcoded_defender
        else:
            fn = lambda c, i: random_defender(c, i, u[i])
        c = _vmap_cmd(fn, ctx, slots)
        kind, power, angle = put(slots, c, kind, power, angle)
    is_agent = jnp.asarray(np.array(layout.is_agent, bool))
    kind = jnp.where(is_agent, ph.NONE, kind)
    cmds = sk.commands_of(kind, power, angle, dtype=dt)
    # memory: recovery-mode flag per player (column 3)
    rec = jax.vmap(lambda i: sk.recovery_mode(ctx, i))(jnp.arange(P))
    mem = jnp.zeros((P, sk.MEMORY_WIDTH), dt).at[:, 3].set(rec.astype(dt))
    if onb_styles:
        mem = mem.at[i_star, 0:3].set(new_intent.astype(dt))
    for ridx, rrows in recv_rows:
        mem = mem.at[ridx, sk.RECEIVE_COLUMNS].set(rrows.astype(dt))
    if onb_styles:
        mem = hear_passes(mem, said[None], layout, offense_style)
    return (cmds, mem, decided) if decisions else (cmds, mem)


def hear_passes(memory, said, layout, offense_style="agent2d"):
    """``memory`` with the pass messages ``said`` (K, 3) (receiver slot or -1, receive point x, y
    world) written into their receivers' rows (behaviours.receiving), for the receivers that
    listen: the scripted offense players of the agent2d style."""
    off_npc = [s for s in layout.offense_slots if not layout.is_agent[s]]
    styles = dict(zip(off_npc, _styles(offense_style, max(len(off_npc), 1), "offense")))
    listens = np.array([styles.get(s) == "agent2d" for s in range(layout.num_players)], bool)
    if not listens.any():
        return memory
    P = layout.num_players
    for k in range(said.shape[0]):
        r = said[k, 0].astype(jnp.int32)
        rc = jnp.clip(r, 0, P - 1)
        hear = (r >= 0) & jnp.asarray(listens)[rc]
        row = sk.pass_message(r, said[k, 1:3], memory.dtype)
        memory = jnp.where(hear, memory.at[rc, sk.RECEIVE_COLUMNS].set(row), memory)
    return memory


__all__ = [
    "STYLES",
    "npc_commands",
    "agent2d_onball",
    "agent2d_defender",
    "agent2d_defender_module",
    "handcoded_onball",
    "handcoded_defender",
    "random_onball",
    "random_defender",
    "basic_offensive_kick",
    "onball_slot",
    "trap",
]
