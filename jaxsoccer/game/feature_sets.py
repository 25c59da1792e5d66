"""HFO's two feature sets for one agent (hfo.md section 3): ``high_level`` (12 + 6T + 3O entries)
and ``low_level`` (58 + 8T + 8O + 1, with the opponent-control rule)."""

from __future__ import annotations

from typing import Optional

import jax.numpy as jnp

from jaxsoccer.behaviours.context import hfo_kickable_distance
from jaxsoccer.game.framing import (
    BALL_SPEED_MAX,
    CONTROL_EXTRA_MAX,
    CONTROL_EXTRA_RATE,
    FEAT_INVALID,
    LANDMARKS,
    MAX_DIST,
    OOB_X_MAX,
    OOB_Y_MAX,
    PLAYER_SPEED_MAX,
    SELF_SPEED_MAX,
    STAMINA_MAX,
    TOL_X,
    TOL_Y,
    AgentView,
    agent_kickable,
    norm,
    pm1,
    proximity,
    selections,
    sincos,
    team_of,
    team_sizes,
)
from jaxsoccer.physics import PhysicsParams, World, kickable_area
from jaxsoccer.sim import field
from jaxsoccer.sim import geometry as geo
from jaxsoccer.sim.geometry import atan2
from jaxsoccer.sim.vecmath import safe_norm

# ----------------------------------------------------------------------------- high level


def kick_tests(world: World, agent_slot, kickable_dist=None, control_area=None):
    """The agent's kickable tests: HFO's own distance (1.03 m) and the server's kickable area
    (1.085 m); ``None`` takes them from HFO's default PhysicsParams."""
    pp = PhysicsParams()
    P, dt = world.num_players, world.pos.dtype
    if kickable_dist is None:
        kickable_dist = hfo_kickable_distance(pp, P, dt)[agent_slot]
    if control_area is None:
        control_area = kickable_area(pp, P, dt)[agent_slot]
    return kickable_dist, control_area


def high_level(world: World, layout, agent_slot, last_action_ok, *, team: Optional[int] = None, kickable_dist=None):
    """HFO's high-level feature vector (spec hfo.md section 2) of the agent in ``agent_slot``.

    Returns ``(12 + 6T + 3O,)`` in the world's float dtype, in HFO's order: 0-1 own position
    (Xn, Yn), 2 body angle / pi, 3-4 ball position, 5 kickable (+-1, ball within ``kickable_dist`` =
    1.03 m), 6 goal-centre distance Dn (the goal the agent attacks for the offense, the goal it
    defends for the defense), 7 global goal direction / pi, 8 open goal angle OAn (always towards
    the goal at x' = +52.5 of the own frame, as HFO does), 9 nearest-opponent distance (-2 when
    O = 0), then per teammate (sorted by distance): open goal angle, distance to its nearest
    opponent, pass opening; teammate (x, y, unum) triples; opponent (x, y, unum) triples; the last
    action flag (+-1 from ``last_action_ok``) and stamina N(s, 0, 8000). Xn(x) = N(x, -5.25,
    57.75) (offense) or N(x, -57.75, 5.25) (defense), Yn(y) = N(y, -37.4, 37.4), Dn(d) =
    N(d, 0, 85.90838), OAn(a) = N(a, 0, pi). Missing players (disabled slots) give -2 entries.
    """
    t = team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = AgentView(world, layout, agent_slot, t)
    kickable_dist, _ = kick_tests(world, agent_slot, kickable_dist, 0.0)
    dt = v.dtype
    x_lo = jnp.where(v.offense, -TOL_X, -field.HALF_LENGTH - TOL_X).astype(dt)
    x_hi = x_lo + (field.HALF_LENGTH + 2 * TOL_X)
    y_lo, y_hi = -field.HALF_WIDTH - TOL_Y, field.HALF_WIDTH + TOL_Y
    Xn = lambda x: norm(x, x_lo, x_hi)
    Yn = lambda y: norm(y, y_lo, y_hi)
    Dn = lambda d: norm(d, 0.0, MAX_DIST)
    An = lambda a: norm(a, -jnp.pi, jnp.pi)
    OAn = lambda a: norm(a, 0.0, jnp.pi)
    inv = jnp.asarray(FEAT_INVALID, dt)

    me = v.me
    gx = jnp.where(v.offense, field.HALF_LENGTH, -field.HALF_LENGTH).astype(dt)
    g = jnp.stack([gx, jnp.zeros((), dt)]) - me
    opp = v.opponent & (v.other_unum > 0)  # blockers / nearest-opponent candidates
    sel_t, sel_o = selections(v, T, O, "high_level", False)
    # one dense selection per team: (x, y, unum) of the sorted players
    tsel = geo.select(sel_t, jnp.concatenate([v.own_pos, v.own_unum.astype(dt)[:, None]], -1))  # (T, 3)
    tpos, tunum = tsel[:, :2], tsel[:, 2]
    # every open angle of the vector in one batched call: the agent's goal opening, then per
    # teammate its goal opening and the pass opening to it (blockers: the opponents)
    # (the blocker intervals seen from the agent serve its goal opening and all its passes)
    src = jnp.concatenate([me[None], tpos], 0)  # (1 + T, 2)
    g_lo, g_hi = geo.goal_interval(src)
    b_lo, b_hi, b_on = geo.blocker_intervals(src, v.other_pos, opp)  # (1 + T, O)
    th = atan2(tpos[:, 1] - me[1], tpos[:, 0] - me[0])
    q = jnp.pi / 4
    pass_on = opp & (v.other_dist < safe_norm(tpos - me)[:, None])  # (T, O): closer than the receiver
    opens = geo.largest_gap(
        jnp.concatenate([g_lo, th - q]),
        jnp.concatenate([g_hi, th + q]),
        jnp.concatenate([b_lo, jnp.broadcast_to(b_lo[0], (T, O))], 0),
        jnp.concatenate([b_hi, jnp.broadcast_to(b_hi[0], (T, O))], 0),
        jnp.concatenate([b_on, pass_on], 0),
    )  # (1 + 2T,): agent's goal opening, teammates' goal openings, pass openings
    head = [
        Xn(me[0]),
        Yn(me[1]),
        An(v.my_body),
        Xn(v.ball[0]),
        Yn(v.ball[1]),
        pm1(agent_kickable(v, kickable_dist), dt),
        Dn(safe_norm(g)),
        An(atan2(g[1], g[0])),
        OAn(opens[0]),
        Dn(jnp.min(jnp.where(opp, v.other_dist, jnp.inf), initial=jnp.inf)) if O > 0 else inv,
    ]
    parts = [jnp.stack(head).astype(dt)]
    if T > 0:
        present = jnp.any(sel_t, axis=-1)
        t_opp = Dn(geo.nearest_dist(tpos, v.other_pos, opp)) if O > 0 else jnp.full((T,), inv)
        t_xyu = jnp.stack([Xn(tpos[:, 0]), Yn(tpos[:, 1]), tunum], axis=-1).reshape(-1)
        parts += [
            jnp.where(present, OAn(opens[1 : 1 + T]), inv),
            jnp.where(present, t_opp, inv),
            jnp.where(present, OAn(opens[1 + T :]), inv),
            jnp.where(jnp.repeat(present, 3), t_xyu, inv),
        ]
    if O > 0:
        present = jnp.any(sel_o, axis=-1)
        osel = geo.select(sel_o, jnp.concatenate([v.other_pos, v.other_unum.astype(dt)[:, None]], -1))
        opos, ounum = osel[:, :2], osel[:, 2]
        o_xyu = jnp.stack([Xn(opos[:, 0]), Yn(opos[:, 1]), ounum], axis=-1).reshape(-1)
        parts.append(jnp.where(jnp.repeat(present, 3), o_xyu, inv))
    parts.append(jnp.stack([pm1(jnp.asarray(last_action_ok, bool), dt), norm(v.stamina, 0.0, STAMINA_MAX)]).astype(dt))
    return jnp.concatenate([p.astype(dt) for p in parts])


# ------------------------------------------------------------------------------ low level


def ball_controlled_by_opponent(world: World, layout, agent_slot, *, team: Optional[int] = None, kickable_dist=None, control_area=None):
    """HFO's opponent-control rule (spec section 3, features 55-57): True when the agent is not
    kickable (``kickable_dist``, 1.03 m) and the opponent nearest to the ball, skipping opponents in a
    tackle countdown, is within ``control_area`` (1.085 m) + min(0.25, 0.02 d_ab) +
    min(0.25, 0.02 d_ao) of the ball (d_ab agent-ball, d_ao agent-opponent, metres). The world model
    then reports the ball at rest."""
    t = team_of(layout, agent_slot, team)
    kickable_dist, control_area = kick_tests(world, agent_slot, kickable_dist, control_area)
    return _opp_control(AgentView(world, layout, agent_slot, t), kickable_dist, control_area)


def _opp_control(v: AgentView, kickable_dist, control_area):
    cand = v.opponent & ~v.other_tackling
    if cand.shape[-1] == 0:
        return jnp.asarray(False)
    d_ob = safe_norm(v.other_pos - v.ball)
    dm = jnp.where(cand, d_ob, jnp.inf)
    nearest = (jnp.arange(cand.shape[-1]) == jnp.argmin(dm)) & cand
    d_min = jnp.min(dm)
    d_ao = jnp.sum(jnp.where(nearest, v.other_dist, 0.0))
    thr = control_area + jnp.minimum(CONTROL_EXTRA_MAX, CONTROL_EXTRA_RATE * v.ball_dist) + jnp.minimum(CONTROL_EXTRA_MAX, CONTROL_EXTRA_RATE * d_ao)
    return ~agent_kickable(v, kickable_dist) & jnp.any(cand) & (d_min <= thr)


def _unit(v):
    """(|v|, cos, sin) of the direction of the 2-vectors ``v`` (..., 2); the zero vector has
    direction 0, i.e. (cos, sin) = (1, 0). No trigonometric call."""
    n = safe_norm(v)
    pos = n > 0
    inv = 1.0 / jnp.where(pos, n, 1.0)
    return n, jnp.where(pos, v[..., 0] * inv, 1.0), jnp.where(pos, v[..., 1] * inv, 0.0)


def _landmark(points, me, cb, sb):
    """(sin, cos) of (direction to the point - body) and the proximity, (..., 3); ``cb, sb`` are
    the cosine and sine of the agent's body angle (angle differences by the addition formulas)."""
    d, c, s = _unit(points - me)
    return jnp.stack([s * cb - c * sb, c * cb + s * sb, proximity(d)], axis=-1)


def _player_blocks(pos, vel, body, me, cb, sb):
    """The 8 low-level entries of each player (n, 8): landmark triple, body (sin, cos), speed,
    velocity direction (sin, cos)."""
    speed, vc, vs = _unit(vel)
    return jnp.concatenate(
        [
            _landmark(pos, me, cb, sb),
            sincos(body),
            jnp.stack([norm(speed, 0.0, PLAYER_SPEED_MAX), vs, vc], axis=-1),
        ],
        axis=-1,
    )


def low_level(
    world: World,
    layout,
    agent_slot,
    last_action_ok,
    *,
    faithful_defense: bool = False,
    team: Optional[int] = None,
    kickable_dist=None,
    control_area=None,
):
    """HFO's low-level feature vector (spec hfo.md section 3) of the agent in ``agent_slot``.

    Returns ``(59 + 9T + 9O,)`` in the world's float dtype, all in [-1, 1]: 0-1 self position /
    velocity valid (+1), 2-3 (sin, cos) of (body - velocity direction), 4 N(speed, 0, 0.46), 5-6
    (sin, cos) of the body angle, 7 stamina, 8 frozen (tackle / foul-charge countdown > 0), 9-11
    collided with ball / player / post in the last step, 12 kickable (1.03 m), 13-45 eleven
    landmarks (sin, cos of direction - body, proximity over 85.90838 m), 46-49 out-of-bounds
    proximities (x and 52.5 - x over 57.75 m, 34 + y and 34 - y over 71.4 m), 50 ball position valid,
    51-53 ball landmark, 54 ball velocity valid, 55 N(ball speed, 0, 5), 56-57 (sin, cos) of the
    global ball-velocity direction (ball at rest under the opponent-control rule), then 8 values per
    listed teammate and opponent (landmark triple, body sin/cos, N(speed, 0, 0.75), velocity
    direction sin/cos; 8 zeros when missing), unums / 100 (-1 missing), and the last-action flag.
    A zero vector's direction is 0. ``faithful_defense``: see the module docstring.
    """
    t = team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = AgentView(world, layout, agent_slot, t)
    kickable_dist, control_area = kick_tests(world, agent_slot, kickable_dist, control_area)
    dt = v.dtype
    one = jnp.ones((), dt)
    me, body = v.me, v.my_body
    sb, cb = jnp.sin(body), jnp.cos(body)
    speed, vc, vs = _unit(v.my_vel)
    ctrl = _opp_control(v, kickable_dist, control_area)
    bspeed, bc, bs = _unit(jnp.where(ctrl, 0.0, v.ball_vel))
    x, y = me[0], me[1]
    self_part = jnp.concatenate(
        [
            jnp.stack([one, one]),
            jnp.stack([sb * vc - cb * vs, cb * vc + sb * vs]),  # (sin, cos) of body - velocity direction
            jnp.stack([norm(speed, 0.0, SELF_SPEED_MAX)]),
            jnp.stack([sb, cb]),
            jnp.stack(
                [
                    norm(v.stamina, 0.0, STAMINA_MAX),
                    pm1(v.frozen, dt),
                    pm1(v.coll_ball, dt),
                    pm1(v.coll_player, dt),
                    pm1(v.coll_post, dt),
                    pm1(agent_kickable(v, kickable_dist), dt),
                ]
            ),
        ]
    ).astype(dt)
    # the landmarks and the ball share one landmark computation
    pts = jnp.concatenate([jnp.asarray(LANDMARKS, dt), v.ball[None]], 0)
    lm = _landmark(pts, me, cb, sb)
    oob = jnp.stack(
        [
            proximity(x, OOB_X_MAX),
            proximity(field.HALF_LENGTH - x, OOB_X_MAX),
            proximity(field.HALF_WIDTH + y, OOB_Y_MAX),
            proximity(field.HALF_WIDTH - y, OOB_Y_MAX),
        ]
    )
    ball_part = jnp.concatenate(
        [
            one[None],
            lm[-1],
            one[None],
            jnp.stack([norm(bspeed, 0.0, BALL_SPEED_MAX), bs, bc]),
        ]
    )
    parts = [self_part, lm[:-1].reshape(-1).astype(dt), oob.astype(dt), ball_part.astype(dt)]
    sel_t, sel_o = selections(v, T, O, "low_level", faithful_defense)
    unums = []
    for sel, n, pos, vel, bd, un in (
        (sel_t, T, v.own_pos, v.own_vel, v.own_body, v.own_unum),
        (sel_o, O, v.other_pos, v.other_vel, v.other_body, v.other_unum),
    ):
        if n == 0:
            continue
        # one dense selection per team: the 8 block entries and unum / 100 + 1 (0 = missing)
        rows = jnp.concatenate([_player_blocks(pos, vel, bd, me, cb, sb), (un / 100.0 + 1.0)[:, None]], -1).astype(dt)
        picked = geo.select(sel, rows, 0.0)  # (n, 9)
        parts.append(picked[:, :8].reshape(-1))
        unums.append(picked[:, 8] - 1.0)
    parts += unums
    parts.append(pm1(jnp.asarray(last_action_ok, bool), dt)[None])
    # the addition formulas can leave a (sin, cos) an ulp beyond 1: keep HFO's [-1, 1] exactly
    return jnp.clip(jnp.concatenate([p.astype(dt) for p in parts]), -1.0, 1.0)
