"""HFO's observation features (spec hfo.md sections 2, 3 and 3.1), computed from the true state.

Two feature sets, both in the observing agent's **own frame** (the offense sees the server frame;
the defense sees it rotated by 180 degrees: x' = -x, y' = -y, angles + pi):

* :func:`high_level` -- 12 + 6T + 3O values (T teammates, O opponents): normalised positions,
  kickable flag, goal distance / direction / opening, nearest-opponent distances, pass openings,
  teammate and opponent (x, y, raw unum) triples, the last-action flag and stamina. Missing entries
  are HFO's -2 sentinel; unums are raw numbers (up to 11).
* :func:`low_level` -- 59 + 9T + 9O values in [-1, 1]: validity flags, (sin, cos) angle pairs,
  proximities (1 - 2 min(d / d_max, 1)), eleven fixed landmarks, out-of-bounds proximities, ball,
  8 values per teammate / opponent, unums / 100 and the last-action flag.

Source of the values (HFO's ``--fullstate`` perception): positions, body angles, stamina and the
stored **post-decay** velocities of the :class:`~jaxsoccer.physics.World`. History-dependent
entries come from the state: frozen = tackle or foul-charge countdown > 0, the collision flags are
the world's last-step flags (``coll_ball`` / ``coll_player`` / ``coll_post``), the last-action flag
is passed in (``EnvState.last_action_ok``). HFO's world-model details that are reproduced:

* kickable means ball centre within **1.03 m** of the agent centre (the server's 1.085 m minus the
  world model's 0.055 m buffer), not 1.085 m;
* the opponent-control rule of the low-level ball velocity (features 55-57): the ball is reported
  at rest when the agent is not kickable and the opponent nearest to the ball (skipping opponents in
  a tackle countdown) is within 1.085 + min(0.25, 0.02 d_ab) + min(0.25, 0.02 d_ao) of it;
* teammates and opponents are sorted by distance from the agent, and the same order is used in
  every block; the low-level set lists only players with own-frame x > 0 (HFO's quirk).

Not reproduced (documented deviations): HFO's rare "forced kickable" world-model case between
1.03 and 1.084 m (it depends on librcsc's interception estimate), and the lag of the opponents'
state at the first observation of a trial (spec 3.1; not reproducible from the true state).

**Defense and the low-level set** (spec 3.1): HFO lists a teammate / opponent only when its
own-frame x > 0, which for a defense agent (whose area is x' < 0) excludes everybody inside the
HFO area: its player blocks are zeros and its unums -1. ``faithful_defense=True`` reproduces that
(the recorded defense data need it); the default (``False``) lists every enabled player for a
defense agent, since the faithful set carries no information about the other players and a
learner could hardly defend with it (flag the deviation when comparing with HFO defense results).
Offense agents always follow HFO's x > 0 rule, which lists every player inside the HFO area.

Everything is pure and jittable: ``agent_slot`` may be a traced int32 (``jax.vmap`` over agents;
it must then be one of ``layout.agent_slots``); only the team sizes T and O must be static, which
they are whenever the agent's team is known (a concrete slot, all controlled agents on one team,
equal team sizes, or ``team=``). The teams are static slices of the player arrays; teammates and
opponents are ordered with one sort per block (a dense counting sort, :func:`geometry.rank_select`)
and picked with one-hot masks (dense, no gathers); directions use :func:`geometry.atan2` and angle
differences the addition formulas (XLA's CPU ``atan2`` / ``sin`` are slow). The output dtype is
the world's float dtype (float32 by default, float64 under x64); :func:`observe` always returns
float32.

Angles are radians, lengths metres, speeds m/cycle.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import field
from jaxsoccer import geometry as geo
from jaxsoccer.physics import World
from jaxsoccer.geometry import atan2
from jaxsoccer.vecmath import safe_norm, wrap_angle

# ------------------------------------------------------------------------------- constants

FEAT_INVALID = -2.0  # HFO's sentinel for missing high-level entries
KICKABLE_AREA = 1.085  # server kickable area: player_size + kickable_margin + ball_size (m)
KICKABLE_DIST = KICKABLE_AREA - 0.055  # HFO's world-model kickable test (m)
# HFO's distance / proximity normaliser sqrt(52.5^2 + 68^2) = 85.90838 m, computed from the formula:
# the spec's table (and field.MAX_HFO_DIST) print 85.9055, an arithmetic slip that the recorded
# vectors contradict (it leaves a 4e-5 error on the high-level goal distance at 55 m).
MAX_DIST = math.hypot(field.HALF_LENGTH, field.PITCH_WIDTH)
TOL_X = 0.1 * field.HALF_LENGTH  # 5.25 m: the high-level x range is widened by this on both sides
TOL_Y = 0.1 * field.HALF_WIDTH  # 3.4 m
SELF_SPEED_MAX = 0.46  # m/cycle (HFO's observedSelfSpeedMax)
PLAYER_SPEED_MAX = 0.75  # m/cycle (observedPlayerSpeedMax)
BALL_SPEED_MAX = 5.0  # m/cycle (observedBallSpeedMax)
STAMINA_MAX = 8000.0
OOB_X_MAX = field.HALF_LENGTH + TOL_X  # 57.75 m
OOB_Y_MAX = field.PITCH_WIDTH + 2 * 0.05 * field.HALF_WIDTH  # 71.4 m
CONTROL_EXTRA_MAX = 0.25  # m, each of the two distance-dependent margins of the control rule
CONTROL_EXTRA_RATE = 0.02  # per metre

# The eleven landmarks of the low-level set (own frame, metres; they do not flip for the defense).
_PA_X = field.HALF_LENGTH - field.PENALTY_AREA_LENGTH  # 36
LANDMARKS = np.array(
    [
        (field.HALF_LENGTH, 0.0),  # 13-15 goal centre
        (field.HALF_LENGTH, -field.GOAL_HALF_WIDTH),  # 16-18 goal post "top"
        (field.HALF_LENGTH, field.GOAL_HALF_WIDTH),  # 19-21 goal post "bottom"
        (_PA_X, 0.0),  # 22-24 penalty box centre
        (_PA_X, -field.PENALTY_AREA_HALF_WIDTH),  # 25-27 penalty box top
        (_PA_X, field.PENALTY_AREA_HALF_WIDTH),  # 28-30 penalty box bottom
        (0.0, 0.0),  # 31-33 centre field
        (0.0, -field.HALF_WIDTH),  # 34-36 corner top-left
        (field.HALF_LENGTH, -field.HALF_WIDTH),  # 37-39 corner top-right
        (field.HALF_LENGTH, field.HALF_WIDTH),  # 40-42 corner bottom-right
        (0.0, field.HALF_WIDTH),  # 43-45 corner bottom-left
    ]
)

LOW_LEVEL_BASE = 58  # self + landmarks + OOB + ball entries
PLAYER_BLOCK = 8  # low-level entries per teammate / opponent
# offsets inside a low-level player block
BLOCK_VEL_DIR = (6, 7)
# velocity-direction entries of the low-level set (besides the per-player block entries 6-7)
SELF_VEL_DIR = (2, 3)
BALL_VEL_DIR = (56, 57)


def high_level_size(num_teammates: int, num_opponents: int) -> int:
    """12 + 6T + 3O."""
    return 12 + 6 * int(num_teammates) + 3 * int(num_opponents)


def low_level_size(num_teammates: int, num_opponents: int) -> int:
    """59 + 9T + 9O."""
    return 59 + 9 * int(num_teammates) + 9 * int(num_opponents)


# ---------------------------------------------------------------------------- normalisers


def norm(v, lo, hi):
    """HFO's N(v, lo, hi) = 2 (clip(v) - lo) / (hi - lo) - 1, in [-1, 1]."""
    v = jnp.clip(v, lo, hi)
    return jnp.clip((v - lo) / (hi - lo) * 2.0 - 1.0, -1.0, 1.0)


def proximity(d, d_max=MAX_DIST):
    """1 - 2 min(max(d, 0) / d_max, 1): +1 co-located (or negative d), -1 at d_max or farther."""
    return 1.0 - 2.0 * jnp.clip(d / d_max, 0.0, 1.0)


def sincos(theta):
    """(sin, cos) stacked on a new last axis."""
    return jnp.stack([jnp.sin(theta), jnp.cos(theta)], axis=-1)


def pm1(b, dtype):
    """Boolean -> +1 / -1."""
    return jnp.where(b, 1.0, -1.0).astype(dtype)


# -------------------------------------------------------------------------- agent framing


def _team_of(layout, agent_slot, team: Optional[int]) -> int:
    """The agent's side (+1 offense, -1 defense) as a static int, or 0 when it may be either but the
    feature sizes do not depend on it."""
    if team is not None and team not in (1, -1):
        raise ValueError(f"team = {team!r}; allowed: 1 (offense) or -1 (defense)")
    if not isinstance(agent_slot, jax.core.Tracer):
        try:
            s = int(np.asarray(agent_slot))
        except (TypeError, ValueError):
            s = None
        if s is not None:
            if not 0 <= s < layout.num_players:
                raise ValueError(f"agent_slot = {s} is out of range; the layout has {layout.num_players} player slots")
            if team is not None and team != layout.side[s]:
                raise ValueError(f"team = {team} but agent_slot {s} plays on side {layout.side[s]}")
            return int(layout.side[s])
    if team is not None:
        return int(team)
    sides = {layout.side[i] for i in layout.agent_slots}
    if len(sides) == 1:
        return int(next(iter(sides)))
    n_off, n_def = len(layout.offense_slots), len(layout.defense_slots)
    if n_off == n_def:
        return 0
    raise ValueError(
        "agent_slot is traced and the controlled agents play on both teams of different sizes "
        f"(offense {n_off}, defense {n_def}), so the feature size is not static; pass team=1 or team=-1"
    )


def team_sizes(layout, team: int) -> Tuple[int, int]:
    """(T, O) for an agent of side ``team`` (+1 offense, -1 defense; 0 = equal team sizes)."""
    n_off, n_def = len(layout.offense_slots), len(layout.defense_slots)
    if team >= 0:
        return n_off - 1, n_def
    return n_def - 1, n_off


def _static_take(x, idx):
    """``x[idx]`` along axis 0 for a static index tuple: a slice when contiguous (no gather)."""
    idx = tuple(int(i) for i in idx)
    if not idx:
        return x[:0]
    if idx == tuple(range(idx[0], idx[0] + len(idx))):
        return x[idx[0] : idx[0] + len(idx)]
    return x[np.asarray(idx)]


class _View:
    """One world seen by one agent: the agent's team ("own", the agent included) and the other team
    as separate fixed-size arrays in the agent's own frame.

    The teams are static slices of the player arrays when the agent's side is static; when it is
    traced (``team == 0``, equal team sizes) the two slices are swapped with ``where``. The agent
    itself is picked from its team with a one-hot mask (no gather)."""

    def __init__(self, world: World, layout, agent_slot, team: int):
        dt = world.pos.dtype
        self.dtype = dt
        slot = jnp.asarray(agent_slot, jnp.int32)
        off, dfn = layout.offense_slots, layout.defense_slots
        ids = jnp.arange(layout.num_players, dtype=jnp.int32)
        if team != 0:
            self.offense = jnp.asarray(team > 0)
            own_slots, other_slots = (off, dfn) if team > 0 else (dfn, off)
            split = lambda x: (_static_take(x, own_slots), _static_take(x, other_slots))
        else:  # traced side, equal team sizes
            self.offense = jnp.any((ids == slot) & (world.side > 0))

            def split(x):
                a, b = _static_take(x, off), _static_take(x, dfn)
                c = self.offense.reshape((1,) * x.ndim)
                return jnp.where(c, a, b), jnp.where(c, b, a)

        sgn = jnp.where(self.offense, 1.0, -1.0).astype(dt)
        self.own_ids, self.other_ids = split(ids)
        pos, vel = world.pos * sgn, world.vel * sgn
        body = wrap_angle(world.body + jnp.where(self.offense, 0.0, jnp.pi).astype(dt))
        (self.own_pos, self.other_pos) = split(pos)
        (self.own_vel, self.other_vel) = split(vel)
        (self.own_body, self.other_body) = split(body)
        (own_en, other_en) = split(world.enabled)
        (self.own_unum, self.other_unum) = split(world.unum)
        (_, self.other_tackling) = split(world.tackle_cycles > 0)
        self.is_self = self.own_ids == slot  # (n_own,)

        def pick(x):  # the agent's entry of an own-team array
            m = self.is_self.reshape(self.is_self.shape + (1,) * (x.ndim - 1))
            if x.dtype == jnp.bool_:
                return jnp.any(m & x, axis=0)
            return jnp.sum(jnp.where(m, x, jnp.zeros((), x.dtype)), axis=0)

        own = lambda x: split(x)[0]
        self.me = pick(self.own_pos)
        self.my_vel = pick(self.own_vel)
        self.my_body = pick(self.own_body)
        self.stamina = pick(own(world.stamina))
        self.frozen = pick(own((world.tackle_cycles > 0) | (world.foul_charge_cycles > 0)))
        self.coll_ball = pick(own(world.coll_ball))
        self.coll_player = pick(own(world.coll_player))
        self.coll_post = pick(own(world.coll_post))
        self.teammate = own_en & ~self.is_self
        self.opponent = other_en
        self.ball = world.ball_pos * sgn
        self.ball_vel = world.ball_vel * sgn
        self.own_dist = safe_norm(self.own_pos - self.me)  # (n_own,) from the agent
        self.other_dist = safe_norm(self.other_pos - self.me)  # (n_other,)
        self.ball_dist = safe_norm(self.ball - self.me)


def _kickable(v: _View, kickable_dist):
    return v.ball_dist <= kickable_dist


def _listed_low_level(v: _View, pos, unum, faithful_defense: bool):
    """HFO's low-level listing rule: own-frame x > 0 and a known unum; a defense agent lists all
    enabled players unless ``faithful_defense``."""
    hfo_rule = (pos[..., 0] > 0) & (unum > 0)
    if faithful_defense:
        return hfo_rule
    return hfo_rule | ~v.offense


def _selections(v: _View, T: int, O: int, feature_set: str, faithful_defense: bool):
    """One-hot (T, n_own) and (O, n_other) selections of the listed players, nearest first."""
    if feature_set == "high_level":
        lt, lo = v.own_unum > 0, v.other_unum > 0
    else:
        lt = _listed_low_level(v, v.own_pos, v.own_unum, faithful_defense)
        lo = _listed_low_level(v, v.other_pos, v.other_unum, faithful_defense)
    return geo.rank_select(v.own_dist, v.teammate & lt, T), geo.rank_select(v.other_dist, v.opponent & lo, O)


def player_order(world: World, layout, agent_slot, *, feature_set: str = "high_level", faithful_defense: bool = False, team: Optional[int] = None):
    """Slots of the players in an agent's teammate and opponent blocks, in feature order:
    ``(T,)`` and ``(O,)`` int32, -1 for a missing entry. ``feature_set`` selects the listing rule
    ('high_level': every enabled player with a unum; 'low_level': HFO's x > 0 rule)."""
    if feature_set not in ("high_level", "low_level"):
        raise ValueError(f"feature_set = {feature_set!r}; allowed: 'high_level', 'low_level'")
    t = _team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = _View(world, layout, agent_slot, t)
    st, so = _selections(v, T, O, feature_set, faithful_defense)
    return geo.select(st, v.own_ids, -1).astype(jnp.int32), geo.select(so, v.other_ids, -1).astype(jnp.int32)


# ----------------------------------------------------------------------------- high level


def high_level(world: World, layout, agent_slot, last_action_ok, *, team: Optional[int] = None, kickable_dist: float = KICKABLE_DIST):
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
    t = _team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = _View(world, layout, agent_slot, t)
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
    sel_t, sel_o = _selections(v, T, O, "high_level", False)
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
        pm1(_kickable(v, kickable_dist), dt),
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


def ball_controlled_by_opponent(world: World, layout, agent_slot, *, team: Optional[int] = None, kickable_dist: float = KICKABLE_DIST, control_area: float = KICKABLE_AREA):
    """HFO's opponent-control rule (spec section 3, features 55-57): True when the agent is not
    kickable (``kickable_dist``, 1.03 m) and the opponent nearest to the ball, skipping opponents in a
    tackle countdown, is within ``control_area`` (1.085 m) + min(0.25, 0.02 d_ab) +
    min(0.25, 0.02 d_ao) of the ball (d_ab agent-ball, d_ao agent-opponent, metres). The world model
    then reports the ball at rest."""
    t = _team_of(layout, agent_slot, team)
    return _opp_control(_View(world, layout, agent_slot, t), kickable_dist, control_area)


def _opp_control(v: _View, kickable_dist, control_area):
    cand = v.opponent & ~v.other_tackling
    if cand.shape[-1] == 0:
        return jnp.asarray(False)
    d_ob = safe_norm(v.other_pos - v.ball)
    dm = jnp.where(cand, d_ob, jnp.inf)
    nearest = (jnp.arange(cand.shape[-1]) == jnp.argmin(dm)) & cand
    d_min = jnp.min(dm)
    d_ao = jnp.sum(jnp.where(nearest, v.other_dist, 0.0))
    thr = control_area + jnp.minimum(CONTROL_EXTRA_MAX, CONTROL_EXTRA_RATE * v.ball_dist) + jnp.minimum(CONTROL_EXTRA_MAX, CONTROL_EXTRA_RATE * d_ao)
    return ~_kickable(v, kickable_dist) & jnp.any(cand) & (d_min <= thr)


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
    kickable_dist: float = KICKABLE_DIST,
    control_area: float = KICKABLE_AREA,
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
    t = _team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = _View(world, layout, agent_slot, t)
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
                    pm1(_kickable(v, kickable_dist), dt),
                ]
            ),
        ]
    ).astype(dt)
    # the landmarks and the ball share one landmark computation
    pts = jnp.concatenate([jnp.asarray(LANDMARKS, dt), v.ball[None]], 0)
    lm = _landmark(pts, me, cb, sb)
    oob = jnp.stack([proximity(x, OOB_X_MAX), proximity(field.HALF_LENGTH - x, OOB_X_MAX), proximity(field.HALF_WIDTH + y, OOB_Y_MAX), proximity(field.HALF_WIDTH - y, OOB_Y_MAX)])
    ball_part = jnp.concatenate(
        [
            one[None],
            lm[-1],
            one[None],
            jnp.stack([norm(bspeed, 0.0, BALL_SPEED_MAX), bs, bc]),
        ]
    )
    parts = [self_part, lm[:-1].reshape(-1).astype(dt), oob.astype(dt), ball_part.astype(dt)]
    sel_t, sel_o = _selections(v, T, O, "low_level", faithful_defense)
    unums = []
    for sel, n, pos, vel, bd, un in ((sel_t, T, v.own_pos, v.own_vel, v.own_body, v.own_unum), (sel_o, O, v.other_pos, v.other_vel, v.other_body, v.other_unum)):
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


# --------------------------------------------------------------------- env-level interface


def _check_obs(cfg):
    if cfg.obs == "pixels":
        raise ValueError("EnvConfig.obs = 'pixels' is not provided by jaxsoccer.features (pixels come from the renderer module); features supports 'high_level' and 'low_level'")
    if cfg.obs not in ("high_level", "low_level"):
        raise ValueError(f"EnvConfig.obs = {cfg.obs!r}; features supports 'high_level' and 'low_level'")


def _agent_groups(layout):
    """[(side, [agent indices], [slots])] for the offense and the defense agents."""
    groups = []
    for side in (1, -1):
        idx = [a for a, s in enumerate(layout.agent_slots) if layout.side[s] == side]
        if idx:
            if idx != list(range(idx[0], idx[-1] + 1)):
                raise ValueError(f"layout.agent_slots = {layout.agent_slots} must list the offense agents first, then the defense agents")
            groups.append((side, idx, [layout.agent_slots[a] for a in idx]))
    return groups


OBS_SUBSETS = ("none", "seed001_defense", "seed004_14")


def subset_indices(name: str, T: int, O: int) -> Tuple[int, ...]:
    """Indices of a published subset of the high-level features (spec hfo.md section 2, variants):

    * ``seed001_defense``: 10 + 3T + 2O + 1 entries -- 0..9, the T teammate-to-opponent distances,
      the teammates' (x, y), the opponents' (x, y) and the last-action flag (seed 001's defender);
    * ``seed004_14``: {0, 1, 2, 3, 4, 5, 9}, teammate goal opening, teammate-to-opponent distance,
      pass opening, teammate (x, y), last action, stamina (14 entries for T = 1).
    """
    mates_xy = [10 + 3 * T + 3 * k + j for k in range(T) for j in (0, 1)]
    last, stamina = 10 + 6 * T + 3 * O, 11 + 6 * T + 3 * O
    if name == "seed001_defense":
        opp_xy = [10 + 6 * T + 3 * k + j for k in range(O) for j in (0, 1)]
        return tuple(range(10)) + tuple(range(10 + T, 10 + 2 * T)) + tuple(mates_xy) + tuple(opp_xy) + (last,)
    if name == "seed004_14":
        return (0, 1, 2, 3, 4, 5, 9) + tuple(range(10, 10 + 3 * T)) + tuple(mates_xy) + (last, stamina)
    raise ValueError(f"unknown obs_subset {name!r}; choose one of {', '.join(OBS_SUBSETS)}")


def _subset_of(cfg, layout, slot):
    name = getattr(cfg, "obs_subset", "none")
    if name == "none":
        return None
    if cfg.obs != "high_level":
        raise ValueError(f"obs_subset = {name!r} selects high-level features; it needs obs = 'high_level', not {cfg.obs!r}")
    return subset_indices(name, *team_sizes(layout, layout.side[slot]))


def feature_sizes(cfg, layout) -> Tuple[int, ...]:
    """The HFO feature count of every controlled agent (``layout.agent_slots`` order)."""
    _check_obs(cfg)
    fn = high_level_size if cfg.obs == "high_level" else low_level_size
    sizes = []
    for s in layout.agent_slots:
        sub = _subset_of(cfg, layout, s)
        sizes.append(len(sub) if sub is not None else fn(*team_sizes(layout, layout.side[s])))
    return tuple(sizes)


def feature_size(cfg, layout) -> int:
    """Width of :func:`observe`'s rows: the largest per-agent feature count (agents of the smaller
    team, when offense and defense agents have different counts, are zero-padded at the end)."""
    sizes = feature_sizes(cfg, layout)
    return max(sizes) if sizes else 0


def observe(state, cfg, layout):
    """Features of every controlled agent: ``(A, feature_size)`` float32, rows in
    ``layout.agent_slots`` order, last-action entries from ``state.last_action_ok`` (A,).

    ``cfg.obs`` selects 'high_level' or 'low_level' ('pixels' raises ``ValueError``); for the
    low-level set ``cfg.faithful_defense_low_level`` selects HFO's empty player blocks for defense
    agents. Each row is exactly the agent's HFO vector; when offense and defense agents have
    different counts the shorter rows are zero-padded at the end (see :func:`feature_sizes`).
    """
    _check_obs(cfg)
    width = feature_size(cfg, layout)
    A = layout.num_agents
    world = state.world
    if A == 0:
        return jnp.zeros((0, width), jnp.float32)
    ok = jnp.asarray(state.last_action_ok, bool)
    out = []
    # layout.agent_slots lists the offense agents first, then the defense agents: the groups are
    # contiguous, so their rows concatenate in agent order
    for side, idx, slots in _agent_groups(layout):
        if cfg.obs == "high_level":
            fn = lambda s, o, side=side: high_level(world, layout, s, o, team=side)
        else:
            fn = lambda s, o, side=side: low_level(world, layout, s, o, team=side, faithful_defense=cfg.faithful_defense_low_level)
        f = jax.vmap(fn)(jnp.asarray(slots, jnp.int32), ok[idx[0] : idx[-1] + 1]).astype(jnp.float32)
        sub = _subset_of(cfg, layout, slots[0])
        if sub is not None:
            f = f[:, jnp.asarray(sub)]
        if f.shape[-1] < width:
            f = jnp.pad(f, ((0, 0), (0, width - f.shape[-1])))
        out.append(f)
    return out[0] if len(out) == 1 else jnp.concatenate(out, axis=0)


def _high_level_bounds(T, O):
    n = high_level_size(T, O)
    lo = np.full(n, -1.0, np.float32)
    hi = np.full(n, 1.0, np.float32)
    if O == 0:
        lo[9] = hi[9] = FEAT_INVALID
    b = 10
    lo[b : b + 3 * T] = FEAT_INVALID  # missing teammates (and all -2 distances when O = 0)
    if O == 0:
        hi[b + T : b + 2 * T] = FEAT_INVALID
    b += 3 * T
    for k in range(T + O):  # (x, y, unum) triples
        lo[b + 3 * k : b + 3 * k + 3] = FEAT_INVALID
        hi[b + 3 * k + 2] = 11.0
    return lo, hi


def feature_bounds(cfg, layout):
    """``(low, high)`` float32 arrays of shape ``(A, feature_size)`` covering every value each entry
    can take: [-1, 1] in general; for the high-level set -2 sentinels where a player may be missing
    (always -2 for the nearest-opponent entry when O = 0) and raw unums up to 11; zero padding is
    [0, 0]. Meant for gymnasium ``Box`` spaces."""
    width = feature_size(cfg, layout)
    A = layout.num_agents
    low = np.zeros((A, width), np.float32)
    high = np.zeros((A, width), np.float32)
    for a, s in enumerate(layout.agent_slots):
        T, O = team_sizes(layout, layout.side[s])
        if cfg.obs == "high_level":
            lo, hi = _high_level_bounds(T, O)
        else:
            n = low_level_size(T, O)
            lo, hi = np.full(n, -1.0, np.float32), np.full(n, 1.0, np.float32)
        sub = _subset_of(cfg, layout, s)
        if sub is not None:
            lo, hi = lo[list(sub)], hi[list(sub)]
        low[a, : lo.size] = lo
        high[a, : hi.size] = hi
    return low, high


__all__ = [
    "FEAT_INVALID",
    "KICKABLE_DIST",
    "KICKABLE_AREA",
    "LANDMARKS",
    "high_level",
    "low_level",
    "observe",
    "feature_size",
    "feature_sizes",
    "feature_bounds",
    "high_level_size",
    "low_level_size",
    "team_sizes",
    "player_order",
    "ball_controlled_by_opponent",
    "norm",
    "proximity",
]
