"""What an agent's features are made of (hfo.md section 3): the normalisation constants and
functions, and the agent's view of a world: its team frame, teammates and opponents in HFO's
order, who can kick."""

from __future__ import annotations

import math
from typing import Optional, Tuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer.physics import World
from jaxsoccer.sim import field
from jaxsoccer.sim import geometry as geo
from jaxsoccer.sim.vecmath import safe_norm, wrap_angle

# ------------------------------------------------------------------------------- constants

FEAT_INVALID = -2.0  # HFO's sentinel for missing high-level entries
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


def team_of(layout, agent_slot, team: Optional[int]) -> int:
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


class AgentView:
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


def agent_kickable(v: AgentView, kickable_dist):
    return v.ball_dist <= kickable_dist


def _listed_low_level(v: AgentView, pos, unum, faithful_defense: bool):
    """HFO's low-level listing rule: own-frame x > 0 and a known unum; a defense agent lists all
    enabled players unless ``faithful_defense``."""
    hfo_rule = (pos[..., 0] > 0) & (unum > 0)
    if faithful_defense:
        return hfo_rule
    return hfo_rule | ~v.offense


def selections(v: AgentView, T: int, O: int, feature_set: str, faithful_defense: bool):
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
    t = team_of(layout, agent_slot, team)
    T, O = team_sizes(layout, t)
    v = AgentView(world, layout, agent_slot, t)
    st, so = selections(v, T, O, feature_set, faithful_defense)
    return geo.select(st, v.own_ids, -1).astype(jnp.int32), geo.select(so, v.other_ids, -1).astype(jnp.int32)
