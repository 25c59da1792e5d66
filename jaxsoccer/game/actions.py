"""Action spaces of the controlled players, compiled to one physics command per cycle.

Modes (``EnvConfig.actions``):

* ``high_level``: a discrete table built from a named action set (``EnvConfig.action_set``), e.g.
  seed 002's {MOVE, SHOOT, DRIBBLE}; PASS and MARK_PLAYER are expanded per teammate / opponent,
  the k-th entry addressing the k-th nearest one (the order of the observation's player blocks).
  Behaviours come from :mod:`jaxsoccer.behaviours`. Legal-action masks follow seed 004 (kickable ->
  SHOOT / PASS / DRIBBLE, otherwise MOVE / GO_TO_BALL / REORIENT / INTERCEPT and NOOP).
* ``low_level``: parameterised ``(type, params)``; types DASH, TURN, TACKLE, KICK; params
  ``(A, 6)`` = dash power [-100, 100], dash direction [-180, 180], turn [-180, 180], tackle
  direction [-180, 180], kick power [0, 100], kick direction [-180, 180] (degrees, relative to
  the body). HFO's client conversions (spec hfo.md 4.0) apply: TURN compensates the inertia,
  DASH directions are rounded to the server's 45-degree steps, KICK is sent only when HFO's
  1.03 m kickable test holds, nothing is sent while frozen, arguments are rounded to 0.001.
* ``mid_level``: parameterised; types KICK_TO, MOVE_TO, DRIBBLE_TO, INTERCEPT; params ``(A, 7)`` =
  kick x, y in [-1, 1] (normalised as the Xn / Yn features of the agent's frame), kick speed
  [0, 3], move x, y, dribble x, y.
* ``dash``: continuous ``(A, 2)`` in [-1, 1]: dash power x 100 and direction x 180 (degrees).
* ``kick``: continuous ``(A, 2)`` in [-1, 1]: HFO's low-level KICK, power x 100 (clipped to
  [0, 100] as HFO's client does) and direction x 180 (degrees); sent only while kickable.
* ``move_kick``: continuous ``(A, 3)`` in [-1, 1]: a target (x, y) in the Xn / Yn scale and a
  speed (mapped to [0, 3] m/cycle): KICK_TO(target, speed) when kickable, else MOVE_TO(target).
* ``any``: HFO's whole vocabulary, ``(ids (A,), params (A, 3))`` with HFO's own parameter
  conventions (PASS and MARK_PLAYER take the raw unum); used by the HFO facade.
"""

from __future__ import annotations

import dataclasses
from typing import Tuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import behaviours as skills
from jaxsoccer import physics as ph
from jaxsoccer.behaviours.context import hfo_kickable_distance
from jaxsoccer.game import spaces
from jaxsoccer.physics import PhysicsParams
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.sim.vecmath import rad2deg, safe_norm, safe_unit, wrap_angle

# HFO action ids (spec hfo.md section 4; HFO's numbering), plus seed 001's thesis behaviours.
# fmt: off
(DASH, TURN, TACKLE, KICK, KICK_TO, MOVE_TO, DRIBBLE_TO, INTERCEPT, MOVE, SHOOT, PASS, DRIBBLE, CATCH, NOOP, QUIT,
 REDUCE_ANGLE_TO_GOAL, MARK_PLAYER, DEFEND_GOAL, GO_TO_BALL, REORIENT) = range(20)
# fmt: on
GO_TO_BALL_THESIS, DEFEND_GOAL_THESIS, BLOCK = 20, 21, 22
ACTION_STRINGS = (
    "Dash",
    "Turn",
    "Tackle",
    "Kick",
    "KickTo",
    "MoveTo",
    "DribbleTo",
    "Intercept",
    "Move",
    "Shoot",
    "Pass",
    "Dribble",
    "Catch",
    "No-op",
    "Quit",
    "Reduce_Angle_To_Goal",
    "Mark_Player",
    "Defend_Goal",
    "Go_To_Ball",
    "Reorient",
    "Go_To_Ball_Thesis",
    "Defend_Goal_Thesis",
    "Block",
)
NUM_PARAMS = {DASH: 2, TURN: 1, TACKLE: 1, KICK: 2, KICK_TO: 3, MOVE_TO: 2, DRIBBLE_TO: 2, PASS: 1, MARK_PLAYER: 1}

CATCH_AIM_DEG = 22.619865  # atan2(catchable_area_w / 2, catchable_area_l) for the default area
X_RANGE = (-5.25, 57.75)  # the Xn normalisation of an offense agent (defense: mirrored)
Y_RANGE = (-37.4, 37.4)

LOW_TYPES = (DASH, TURN, TACKLE, KICK)
LOW_LOW = np.array([-100.0, -180.0, -180.0, -180.0, 0.0, -180.0], np.float32)
LOW_HIGH = np.array([100.0, 180.0, 180.0, 180.0, 100.0, 180.0], np.float32)
MID_TYPES = (KICK_TO, MOVE_TO, DRIBBLE_TO, INTERCEPT)
MID_LOW = np.array([-1.0, -1.0, 0.0, -1.0, -1.0, -1.0, -1.0], np.float32)
MID_HIGH = np.array([1.0, 1.0, 3.0, 1.0, 1.0, 1.0, 1.0], np.float32)

ACTION_SETS = ("hfo_offense", "seed002", "seed004", "sarsa_offense", "hfo_defense", "seed001_defense", "goalie")


def action_table(name: str, T: int, O: int) -> Tuple[Tuple[int, int], ...]:
    """The discrete table of a named set: ((action id, argument), ...); the argument of PASS /
    MARK_PLAYER is the rank of the teammate / opponent by distance (0 = nearest)."""
    passes = tuple((PASS, k) for k in range(T))
    marks = tuple((MARK_PLAYER, k) for k in range(O))
    one = lambda *a: tuple((x, 0) for x in a)
    if name == "hfo_offense":
        return one(MOVE, SHOOT, DRIBBLE) + passes + one(GO_TO_BALL, INTERCEPT, REORIENT, NOOP)
    if name == "seed002":
        return one(MOVE, SHOOT, DRIBBLE)
    if name == "seed004":
        return one(MOVE, SHOOT) + passes + one(DRIBBLE, GO_TO_BALL, REORIENT)
    if name == "sarsa_offense":
        return one(SHOOT, DRIBBLE) + passes
    if name == "hfo_defense":
        return one(MOVE, REDUCE_ANGLE_TO_GOAL, GO_TO_BALL, NOOP, DEFEND_GOAL) + marks
    if name == "seed001_defense":
        return one(MOVE, GO_TO_BALL_THESIS, DEFEND_GOAL_THESIS, BLOCK)
    if name == "goalie":
        return one(MOVE, CATCH, GO_TO_BALL, DEFEND_GOAL, NOOP)
    raise ValueError(f"unknown action set {name!r}; choose one of {', '.join(ACTION_SETS)}")


def table_names(table):
    return tuple(ACTION_STRINGS[a] + (f"({k})" if a in (PASS, MARK_PLAYER) else "") for a, k in table)


@dataclasses.dataclass(frozen=True)
class ActionSpec:
    """Static description of the action interface of an environment."""

    mode: str
    table: Tuple[Tuple[int, int], ...]  # high level only
    num_agents: int
    num_teammates: int
    num_opponents: int
    masked: bool

    @property
    def num_discrete(self) -> int:
        """Size of the discrete part: table entries, or the number of action types."""
        if self.mode == "high_level":
            return len(self.table)
        if self.mode in ("low_level", "mid_level"):
            return 4
        if self.mode == "any":
            return len(ACTION_STRINGS)
        return 1

    def space(self):
        A = self.num_agents
        if self.mode == "high_level":
            return spaces.Discrete(len(self.table), shape=(A,))
        if self.mode == "low_level":
            return spaces.Tuple([spaces.Discrete(4, shape=(A,)), spaces.Box(np.broadcast_to(LOW_LOW, (A, 6)), np.broadcast_to(LOW_HIGH, (A, 6)), (A, 6))])
        if self.mode == "mid_level":
            return spaces.Tuple([spaces.Discrete(4, shape=(A,)), spaces.Box(np.broadcast_to(MID_LOW, (A, 7)), np.broadcast_to(MID_HIGH, (A, 7)), (A, 7))])
        if self.mode in ("dash", "kick"):
            return spaces.Box(-1.0, 1.0, (A, 2))
        if self.mode == "move_kick":
            return spaces.Box(-1.0, 1.0, (A, 3))
        if self.mode == "any":
            return spaces.Tuple([spaces.Discrete(len(ACTION_STRINGS), shape=(A,)), spaces.Box(-180.0, 180.0, (A, 3))])
        raise AssertionError(self.mode)

    def names(self):
        if self.mode == "high_level":
            return table_names(self.table)
        if self.mode == "low_level":
            return tuple(ACTION_STRINGS[a] for a in LOW_TYPES)
        if self.mode == "mid_level":
            return tuple(ACTION_STRINGS[a] for a in MID_TYPES)
        return (self.mode,)


CONTINUOUS_MODES = ("dash", "kick", "move_kick")
ANY_ALLOWED = tuple(i for i in range(len(ACTION_STRINGS)) if i != QUIT)  # QUIT is the facade's business


def make_spec(cfg, layout) -> ActionSpec:
    A = layout.num_agents
    n_off, n_def = len(layout.offense_slots), len(layout.defense_slots)
    # every agent of a team sees the same T and O; a mixed offense/defense set of agents uses the
    # offense team's counts for the table (defense sets size by the offense count as opponents)
    if cfg.offense_agents > 0:
        T, O = n_off - 1, n_def
    else:
        T, O = n_def - 1, n_off
    mode = cfg.actions
    table = ()
    if mode == "high_level":
        set_name = cfg.action_set
        if set_name == "hfo_offense" and cfg.offense_agents == 0:
            set_name = "hfo_defense"  # the default offense set makes no sense for defenders
        table = action_table(set_name, T, O)
        if cfg.offense_agents > 0 and cfg.defense_agents > 0:
            raise ValueError("high-level actions for offense and defense agents in one env need one shared table; use two envs or low-level actions")
    return ActionSpec(mode=mode, table=table, num_agents=A, num_teammates=T, num_opponents=O, masked=cfg.action_mask)


# --------------------------------------------------------------------------------- validation


def validate(spec: ActionSpec, action):
    """Raise ValueError for actions of the wrong shape or (when concrete) out of range."""
    A = spec.num_agents
    concrete = lambda x: not isinstance(x, jax.core.Tracer)
    if spec.mode == "high_level":
        a = jnp.asarray(action)
        if a.shape != (A,):
            raise ValueError(f"action has shape {a.shape}; this env takes ({A},) integer actions (one per controlled agent)")
        if concrete(action):
            an = np.asarray(action)
            if an.dtype.kind not in "iu":
                raise ValueError(f"discrete actions must be integers, got dtype {an.dtype}")
            if np.any((an < 0) | (an >= len(spec.table))):
                raise ValueError(f"discrete action {an.tolist()} out of range; allowed 0..{len(spec.table) - 1} ({', '.join(spec.names())})")
        return
    if spec.mode in ("low_level", "mid_level", "any"):
        if not isinstance(action, (tuple, list)) or len(action) != 2:
            raise ValueError(f"{spec.mode} actions are a tuple (types ({A},) int, params ({A}, k) float), got {type(action).__name__}")
        t, p = jnp.asarray(action[0]), jnp.asarray(action[1])
        _check_finite(action[1], "action parameters")
        k = {"low_level": 6, "mid_level": 7, "any": 3}[spec.mode]
        if spec.mode == "any":
            if t.shape != (A,) or p.shape != (A, k):
                raise ValueError(f"'any' action shapes {t.shape}, {p.shape}; expected ({A},) and ({A}, 3)")
            if concrete(action[0]):
                tn = np.asarray(action[0])
                bad = [int(x) for x in tn.ravel() if int(x) not in ANY_ALLOWED]
                if bad:
                    raise ValueError(f"HFO action id(s) {bad} not available; allowed: " + ", ".join(f"{i} {ACTION_STRINGS[i]}" for i in ANY_ALLOWED))
            return
        if t.shape != (A,) or p.shape != (A, k):
            raise ValueError(f"{spec.mode} action shapes {t.shape}, {p.shape}; expected ({A},) and ({A}, {k})")
        if concrete(action[0]):
            tn = np.asarray(action[0])
            if np.any((tn < 0) | (tn >= 4)):
                raise ValueError(f"action type {tn.tolist()} out of range; allowed 0..3 ({', '.join(spec.names())})")
        return
    k = 2 if spec.mode in ("dash", "kick") else 3
    a = jnp.asarray(action)
    if a.shape != (A, k):
        raise ValueError(f"{spec.mode} actions have shape ({A}, {k}), got {a.shape}")
    _check_finite(action, f"{spec.mode} actions")


def _check_finite(x, what):
    """Concrete (not traced) values only: under ``jit`` :func:`sanitise` handles them."""
    if not isinstance(x, jax.core.Tracer) and not np.all(np.isfinite(np.asarray(x, np.float64))):
        raise ValueError(f"{what} must be finite, got {np.asarray(x).tolist()}")


def sanitise(spec: ActionSpec, action):
    """``(action, invalid (A,) bool)``: the malformed actions of a (possibly traced) batch replaced
    by harmless ones and flagged. Malformed: a discrete action or action type out of range (or not
    a whole number), an HFO action id the mode does not offer, or a non-finite parameter. The env
    turns a flagged agent's command into no command at all for that cycle (as HFO's server ignores
    a malformed command) and reports it in ``info["invalid_actions"]``; finite out-of-range
    parameters are clipped as HFO's client clips them. Valid actions pass through unchanged."""
    A = spec.num_agents
    finite_rows = lambda x: jnp.all(jnp.isfinite(x), axis=-1)

    def ids(x, allowed):
        x = jnp.asarray(x)
        xf = x.astype(jnp.float32)
        ok = jnp.isfinite(xf) & (xf == jnp.round(xf)) & (xf >= 0) & (xf < allowed)
        return jnp.where(ok, x, 0).astype(jnp.int32), ok

    if spec.mode == "high_level":
        a, ok = ids(action, len(spec.table))
        return a, ~ok
    if spec.mode in ("low_level", "mid_level", "any"):
        t, ok = ids(action[0], len(ACTION_STRINGS) if spec.mode == "any" else 4)
        if spec.mode == "any":
            ok &= jnp.isin(t, jnp.asarray(ANY_ALLOWED, jnp.int32))
        p = jnp.asarray(action[1])
        ok &= finite_rows(p)
        return (jnp.where(ok, t, NOOP if spec.mode == "any" else 0).astype(jnp.int32), jnp.where(jnp.isfinite(p), p, 0.0).astype(p.dtype)), ~ok
    a = jnp.asarray(action)
    ok = finite_rows(a) if A else jnp.zeros((0,), bool)
    return jnp.where(jnp.isfinite(a), a, 0.0).astype(a.dtype), ~ok


# ------------------------------------------------------------------------- low-level (spec 4.0)


@jax.custom_jvp
def _r3(x):
    """HFO's client rounds powers, moments and directions to 0.001 (its text format); the
    derivative is taken as 1 (straight through), so gradients reach the commanded values."""
    return jnp.round(x * 1000.0) / 1000.0


_r3.defjvp(lambda primals, tangents: (_r3(primals[0]), tangents[0]))


def _norm_deg(d):
    return rad2deg(wrap_angle(jnp.deg2rad(d)))


def low_level_command(world, params, i, atype, p):
    """HFO's conversion of one low-level action of player slot ``i``: (kind, power, angle, ok)."""
    pp = params.physics
    frozen = (world.tackle_cycles[i] > 0) | (world.foul_charge_cycles[i] > 0)
    speed = safe_norm(world.vel[i])
    stamina = world.stamina[i]
    extra = jnp.broadcast_to(jnp.asarray(pp.extra_stamina), world.stamina.shape)[i]
    inertia = jnp.broadcast_to(jnp.asarray(pp.inertia_moment), world.stamina.shape)[i]
    kickable = safe_norm(world.ball_pos - world.pos[i]) <= hfo_kickable_distance(pp, world.num_players, world.pos.dtype)[i]
    # DASH
    dpow = jnp.clip(p[0], pp.min_dash_power, pp.max_dash_power)
    avail = stamina + extra
    dpow = jnp.where(dpow >= 0, jnp.minimum(dpow, avail), jnp.maximum(dpow, -avail / 2.0))
    ddir = _norm_deg(p[1])
    ddir = ph.quantise_dash_direction(
        ddir, jnp.asarray(pp.dash_angle_step, ddir.dtype), atype == 0, jnp.asarray(pp.dash_direction_straight_through, ddir.dtype)
    )
    # TURN: the wanted change of body angle, compensated for the inertia
    moment = jnp.clip(_norm_deg(p[2]) * (1.0 + inertia * speed), pp.minmoment, pp.maxmoment)
    # TACKLE / KICK
    tdir = _norm_deg(p[3])
    kpow = jnp.clip(p[4], 0.0, pp.maxpower)
    kdir = _norm_deg(p[5])
    kinds = jnp.array([ph.DASH, ph.TURN, ph.TACKLE, ph.KICK])
    kind = kinds[atype]
    power = jnp.stack([_r3(dpow), 0.0, 0.0, _r3(kpow)])[atype]
    angle = jnp.stack([ddir, _r3(moment), _r3(tdir), kdir])[atype]
    send = ~frozen & jnp.where(atype == 3, kickable, True)
    ok = send
    return jnp.where(send, kind, ph.NONE).astype(jnp.int32), power, angle, ok


def denormalise_target(xy, side):
    """Mid-level (x, y) in [-1, 1] (the agent's Xn / Yn scale) -> world-frame metres."""
    x = X_RANGE[0] + (xy[..., 0] + 1.0) * (X_RANGE[1] - X_RANGE[0]) / 2.0
    y = Y_RANGE[0] + (xy[..., 1] + 1.0) * (Y_RANGE[1] - Y_RANGE[0]) / 2.0
    s = jnp.asarray(side, xy.dtype)
    return jnp.stack([x * s, y * s], -1)


# -------------------------------------------------------------------------------- dispatch


def _rank_slots(world, layout, i, teammates: bool):
    """Slots of player i's teammates (or opponents) sorted by distance from i (nearest first)."""
    side = jnp.asarray(layout.side)
    P = layout.num_players
    idx = jnp.arange(P)
    mine = side == side[i]
    group = (mine & (idx != i)) if teammates else ~mine
    d = safe_norm(world.pos - world.pos[i])
    d = jnp.where(group & world.enabled, d, jnp.inf)
    return jnp.argsort(d)


# Behaviours cheap enough to compute densely for every game; the others run through sparse_cond
# (only for the games whose agent chose them).
DENSE_BEHAVIOURS = (NOOP, REORIENT, GO_TO_BALL, CATCH, MOVE_TO)
# the behaviours that need the ball: their planners run only where the player can kick it (and,
# for PASS, names a valid receiver); elsewhere their exact no-ball result is cheap (_no_ball)
NEEDS_BALL = (SHOOT, PASS, KICK_TO, DRIBBLE)


def agent_commands(spec: ActionSpec, state, action, params, layout, key, *, dense: bool = False, ctx=None):
    """Commands for the controlled players: (physics.Commands over all P slots with NONE for the
    others, ok (A,) = the success value of each agent's behaviour, HFO's last-action flag,
    intents (A, 4) = each agent's queued intention after this cycle, for its memory row,
    said (A, 3) = the pass message each agent says, (receiver slot or -1, receive point x, y)
    in world metres: HFO's ``Force_Pass`` announces its pass to the receiver).

    ``dense=True`` computes every behaviour of the table for every game (differentiable mode);
    otherwise the planners run only for the games whose agent chose them (``sparse_cond``).
    ``ctx``: the cycle's SkillContext when the caller has built it (the env shares one with the
    scripted players); None builds it from ``state``."""

    world = state.world
    A = spec.num_agents
    slots = jnp.asarray(layout.agent_slots, jnp.int32)
    P = layout.num_players
    no_intents = jnp.zeros((A, skills.INTENT_WIDTH), world.pos.dtype)
    silent = jnp.zeros((A, 3), world.pos.dtype).at[:, 0].set(-1.0)
    if A == 0:
        return ph.Commands.none(P, world.pos.dtype), jnp.zeros((0,), bool), no_intents, silent
    sides = jnp.asarray(layout.side)[slots]

    if spec.mode == "low_level":
        t, p = action
        kind, power, angle, ok = jax.vmap(lambda i, a, q: low_level_command(world, params, i, a, q))(
            slots, jnp.asarray(t, jnp.int32), jnp.asarray(p, world.pos.dtype)
        )
        return _scatter(world, P, slots, kind, power, angle), ok, no_intents, silent
    if spec.mode == "dash":
        a = jnp.clip(jnp.asarray(action, world.pos.dtype), -1.0, 1.0)
        q = jnp.zeros((A, 6), world.pos.dtype).at[:, 0].set(100.0 * a[:, 0]).at[:, 1].set(180.0 * a[:, 1])
        kind, power, angle, ok = jax.vmap(lambda i, q: low_level_command(world, params, i, jnp.int32(0), q))(slots, q)
        return _scatter(world, P, slots, kind, power, angle), ok, no_intents, silent
    if spec.mode == "kick":
        a = jnp.clip(jnp.asarray(action, world.pos.dtype), -1.0, 1.0)
        q = jnp.zeros((A, 6), world.pos.dtype).at[:, 4].set(100.0 * a[:, 0]).at[:, 5].set(180.0 * a[:, 1])
        kind, power, angle, ok = jax.vmap(lambda i, q: low_level_command(world, params, i, jnp.int32(3), q))(slots, q)
        return _scatter(world, P, slots, kind, power, angle), ok, no_intents, silent
    ctx = skills.SkillContext.create(world, params, layout, state.npc_memory, dense=dense) if ctx is None else ctx
    if spec.mode == "any":
        return _any_commands(spec, world, params, layout, ctx, slots, action, dense)
    if spec.mode == "high_level":
        entry = jnp.asarray(spec.table, jnp.int32)[jnp.asarray(action, jnp.int32)]  # (A, 2)
        aid, arg = entry[:, 0], entry[:, 1]
        xy = jnp.zeros((A, 2), world.pos.dtype)
        speed = jnp.zeros((A,), world.pos.dtype)
        used = sorted({a for a, _ in spec.table})
    elif spec.mode == "mid_level":
        t, p = action
        t = jnp.clip(jnp.asarray(t, jnp.int32), 0, 3)
        p = jnp.asarray(p, world.pos.dtype)
        aid = jnp.asarray(MID_TYPES, jnp.int32)[t]
        arg = jnp.zeros((A,), jnp.int32)
        pick = jnp.stack([p[:, 0:2], p[:, 3:5], p[:, 5:7], p[:, 3:5]], 1)[jnp.arange(A), t]
        xy = denormalise_target(jnp.clip(pick, -1.0, 1.0), sides)
        speed = jnp.clip(p[:, 2], 0.0, 3.0)
        used = sorted(set(MID_TYPES))
    else:  # move_kick
        a = jnp.clip(jnp.asarray(action, world.pos.dtype), -1.0, 1.0)
        xy = denormalise_target(a[:, :2], sides)
        speed = 1.5 * (a[:, 2] + 1.0)
        kick = safe_norm(world.ball_pos[None, :] - world.pos[slots]) <= hfo_kickable_distance(params.physics, world.num_players, world.pos.dtype)[slots]
        aid = jnp.where(kick, KICK_TO, MOVE_TO).astype(jnp.int32)
        arg = jnp.zeros((A,), jnp.int32)
        used = [KICK_TO, MOVE_TO]
    outs = []
    for k, slot in enumerate(layout.agent_slots):  # static loop: A is small, and the planners'
        mates = _rank_slots(world, layout, slot, True)  # compaction must see the game batch axis
        opps = _rank_slots(world, layout, slot, False)
        outs.append(_dispatch(skills, ctx, slot, used, aid[k], (mates[arg[k]], opps[arg[k]], xy[k], speed[k]), dense))
    kind, power, angle, ok, intents, said = (jnp.stack(z) for z in zip(*outs))
    return _scatter(world, P, slots, kind, power, angle), ok, intents, said


def _dispatch(skills, ctx, slot, used, aid, args, dense):
    """(kind, power, angle, ok, intent, said) of behaviour ``aid`` (one of ``used``) for player
    ``slot`` (static); ``intent`` is the agent's new queued intention row (zeros unless DRIBBLE or
    REORIENT continued or queued one), ``said`` its pass message (receiver -1: none)."""

    dt = ctx.world.pos.dtype
    # (the branches run under custom_vmap: they build their constants inside, never close over arrays)
    none = lambda x: (skills.BodyCmd.make(ph.NONE, 0.0, 0.0, False, dtype=dt), jnp.zeros((skills.INTENT_WIDTH,), dt), jnp.asarray([-1.0, 0.0, 0.0], dt))
    outs = []
    for b in used:
        fn = lambda x, b=b: _behaviour(skills, b, x[0], slot, *x[1])
        if b in DENSE_BEHAVIOURS:
            c, m, said = fn((ctx, args))
        elif b in NEEDS_BALL:
            gate = _can_play(skills, b, ctx, slot, args[0])
            full = sparse_cond((aid == b) & gate, fn, none, (ctx, args), dense=dense)
            c, m, said = jax.tree.map(lambda f, n: jnp.where(gate, f, n), full, _no_ball(skills, b, ctx, slot))
        else:
            c, m, said = sparse_cond(aid == b, fn, none, (ctx, args), dense=dense)
        outs.append((c.kind.astype(jnp.int32), c.power.astype(dt), c.angle.astype(dt), c.ok, m.astype(dt), said.astype(dt)))
    sel = jnp.argmax(jnp.asarray(used) == aid)
    return tuple(jnp.stack(z)[sel] for z in zip(*outs))


def _can_play(skills, b, ctx, i, mate):
    """Whether ball-needing behaviour ``b`` can do more than its no-ball result for player i."""
    if b == PASS:
        return ctx.kickable[i] & skills.valid_receiver(ctx, i, mate)
    if b == DRIBBLE:
        return ctx.kickable[i] & ~ctx.frozen[i]
    return ctx.kickable[i]


def _no_ball(skills, b, ctx, i):
    """The exact result (command, intent, pass message) of ball-needing behaviour ``b`` where
    :func:`_can_play` is False: DRIBBLE continues its queued intention; SHOOT / KICK_TO / PASS
    send nothing (PASS is still a success after a collision with the ball, as HFO counts it)."""
    dt = ctx.world.pos.dtype
    silent = jnp.asarray([-1.0, 0.0, 0.0], dt)
    intent = ctx.memory[i, INTENT_COLUMNS]
    if b == DRIBBLE:
        c, m = skills.dribble_without_ball(ctx, i, intent)
        return c, m, silent
    ok = ctx.world.coll_ball[i] if b == PASS else jnp.asarray(False)
    return skills.cmd_none(ok, dt), jnp.zeros_like(intent), silent


def _any_commands(spec, world, params, layout, ctx, slots, action, dense=False):
    """HFO's whole vocabulary: low-level ids through the client conversions, the rest through the
    behaviours; PASS / MARK_PLAYER take the teammate's / opponent's unum as HFO does."""

    ids, prm = action
    ids = jnp.asarray(ids, jnp.int32)
    prm = jnp.asarray(prm, world.pos.dtype)
    P = layout.num_players
    unum = jnp.asarray(layout.unum)
    side = jnp.asarray(layout.side)
    behaviours = [b for b in ANY_ALLOWED if b > KICK]
    outs = []
    for k, i in enumerate(layout.agent_slots):
        a, q = ids[k], prm[k]
        low_t = jnp.clip(jnp.where(a == KICK, 3, a), 0, 3)
        lq = jnp.stack([q[0], q[1], q[0], q[0], q[0], q[1]])
        lk, lp, la, lok = low_level_command(world, params, i, low_t, lq)
        target = denormalise_target(jnp.clip(q[:2], -1.0, 1.0), layout.side[i])
        match = lambda same: (unum == jnp.round(q[0]).astype(jnp.int32)) & ((side == layout.side[i]) == same) & (jnp.arange(P) != i) & world.enabled
        mate, opp = match(True), match(False)
        hk, hp, ha, hok, hint, hsaid = _dispatch(skills, ctx, i, behaviours, a, (jnp.argmax(mate), jnp.argmax(opp), target, jnp.clip(q[2], 0.0, 3.0)), dense)
        # PASS / MARK_PLAYER naming no such player: no command, failure (HFO's agent finds nobody)
        unknown = ((a == PASS) & ~jnp.any(mate)) | ((a == MARK_PLAYER) & ~jnp.any(opp))
        hk, hok = jnp.where(unknown, ph.NONE, hk), hok & ~unknown
        is_low = a <= KICK
        hsaid = jnp.where(unknown, hsaid.at[0].set(-1.0), hsaid)
        outs.append(
            (
                jnp.where(is_low, lk, hk),
                jnp.where(is_low, lp, hp),
                jnp.where(is_low, la, ha),
                jnp.where(is_low, lok, hok),
                jnp.where(is_low, 0.0, hint),
                jnp.where(is_low, hsaid.at[0].set(-1.0), hsaid),
            )
        )
    kind, power, angle, ok, intents, said = (jnp.stack(z) for z in zip(*outs))
    return _scatter(world, P, slots, kind, power, angle), ok, intents, said


def _scatter(world, P, slots, kind, power, angle):
    full_kind = jnp.zeros((P,), jnp.int32).at[slots].set(kind)
    full_pow = jnp.zeros((P,), world.pos.dtype).at[slots].set(power)
    full_ang = jnp.zeros((P,), world.pos.dtype).at[slots].set(angle)
    return skills.commands_of(full_kind, full_pow, full_ang, dtype=world.pos.dtype)


# the behaviours that read and write the agent's queued intention (agent memory columns 4-7)
_WITH_INTENT = (DRIBBLE, REORIENT)
INTENT_COLUMNS = slice(4, 8)

# HFO action id -> (the behaviour in jaxsoccer.behaviours, which of mate / opp / target / speed it takes)
_BEHAVIOURS = {
    MOVE: ("move", ()),
    SHOOT: ("shoot", ()),
    PASS: ("pass_to", ("mate",)),
    DRIBBLE: ("dribble_agent", ()),
    GO_TO_BALL: ("go_to_ball", ()),
    INTERCEPT: ("intercept_behaviour", ()),
    REORIENT: ("reorient_agent", ()),
    NOOP: ("noop", ()),
    CATCH: ("catch", ()),
    REDUCE_ANGLE_TO_GOAL: ("reduce_angle_to_goal", ()),
    DEFEND_GOAL: ("defend_goal", ()),
    MARK_PLAYER: ("mark_player", ("opp",)),
    KICK_TO: ("kick_to", ("target", "speed")),
    MOVE_TO: ("move_to", ("target",)),
    DRIBBLE_TO: ("dribble_to_behaviour", ("target",)),
    GO_TO_BALL_THESIS: ("go_to_ball_thesis", ()),
    DEFEND_GOAL_THESIS: ("defend_goal_thesis", ()),
    BLOCK: ("block", ()),
}


def _behaviour(skills, b, ctx, i, mate, opp, target, speed):
    """(skills.BodyCmd, new intent row, pass message) of the behaviour with HFO action id ``b`` for
    player ``i``. PASS announces its receive point pushed 1 m further along the pass, as HFO's
    ``Force_Pass`` does, whenever its kick is issued."""
    if b not in _BEHAVIOURS:
        raise ValueError(f"action {ACTION_STRINGS[b]} is not available as a behaviour")
    name, extra = _BEHAVIOURS[b]
    intent = ctx.memory[i, INTENT_COLUMNS]
    dt = ctx.world.pos.dtype
    silent = jnp.asarray([-1.0, 0.0, 0.0], dt)
    if b in _WITH_INTENT:
        return (*getattr(skills, name)(ctx, i, intent), silent)
    if b == PASS:
        c, pt = skills.pass_to_info(ctx, i, mate)
        said_pt = pt + safe_unit(pt - ctx.world.pos[i])
        kicks = c.ok & (c.kind == ph.KICK)
        said = jnp.concatenate([jnp.asarray(mate, dt)[None], said_pt.astype(dt)])
        return c, jnp.zeros_like(intent), jnp.where(kicks, said, silent)
    given = {"mate": mate, "opp": opp, "target": target, "speed": speed}
    return getattr(skills, name)(ctx, i, *(given[a] for a in extra)), jnp.zeros_like(intent), silent


def action_mask(spec: ActionSpec, world, layout, physics=None):
    """(A, n) legal actions: seed 004's masks for offense tables, CATCH only for the goalie.
    ``physics``: the PhysicsParams behind HFO's kickable test (default: HFO's defaults)."""
    A = spec.num_agents
    n = spec.num_discrete
    if A == 0:
        return jnp.zeros((0, n), bool)
    slots = jnp.asarray(layout.agent_slots, jnp.int32)
    pp = PhysicsParams() if physics is None else physics
    kick = safe_norm(world.ball_pos[None, :] - world.pos[slots]) <= hfo_kickable_distance(pp, world.num_players, world.pos.dtype)[slots]  # (A,)
    if spec.mode != "high_level":
        if spec.mode == "low_level":  # KICK only when HFO's client would send it
            return jnp.ones((A, 4), bool).at[:, 3].set(kick)
        if spec.mode == "any":
            return jnp.ones((A, len(ACTION_STRINGS)), bool).at[:, QUIT].set(False)
        return jnp.ones((A, n), bool)
    ids = np.array([a for a, _ in spec.table])
    with_ball = np.isin(ids, [SHOOT, PASS, DRIBBLE, KICK_TO])  # seed 004: the ball must be played
    without = np.isin(ids, [MOVE, GO_TO_BALL, REORIENT, INTERCEPT, MOVE_TO, NOOP])
    goalie = jnp.asarray(layout.goalie)[slots]
    base = jnp.ones((A, n), bool)
    if spec.masked and np.any(np.isin(ids, [SHOOT, PASS, DRIBBLE])):
        m = jnp.where(kick[:, None], jnp.asarray(with_ball)[None, :], jnp.asarray(without)[None, :])
        m = jnp.where(jnp.any(m, 1, keepdims=True), m, True)  # never leave an agent without an action
        base = m
    catch = jnp.asarray(ids == CATCH)
    base = base & ~(catch[None, :] & ~goalie[:, None])
    return jnp.where(jnp.any(base, 1, keepdims=True), base, True)
