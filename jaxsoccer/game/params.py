"""Environment configuration: ``EnvConfig`` (static: fixes shapes and branches) and ``EnvParams``
(a traced pytree: physics parameters, referee limits, spawn ranges; vmappable for domain
randomisation). Every option of the HFO launcher (spec hfo.md section 1.1) is a field of one of
them, with HFO's default.

The player slots of a world follow from the config (``Layout``): offense first, in ascending unum
(the server's join order), then defense in ascending unum. Offense takes unums from
11, 7, 8, 9, 10, 6, 3, 2, 4, 5; the controlled offense agents get the first entries of that list.
Defense takes 1, 2, 3, 4, 5, 6, 7, 8, 11, 9, 10; unum 1 is the goalie; defense agents take the
highest unums unless ``agent_play_goalie`` (then the lowest: the first agent is the goalie).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Tuple

import jax
import numpy as np
from flax import struct

from jaxsoccer.physics import PhysicsParams

OFFENSE_UNUMS = (11, 7, 8, 9, 10, 6, 3, 2, 4, 5)
DEFENSE_UNUMS = (1, 2, 3, 4, 5, 6, 7, 8, 11, 9, 10)
MAX_OFFENSE, MAX_DEFENSE = 10, 11

OBS_MODES = ("high_level", "low_level", "pixels", "skill_go_to_ball", "skill_shoot")
ACTION_MODES = ("high_level", "mid_level", "low_level", "dash", "kick", "move_kick", "any")
NPC_STYLES = ("agent2d", "handcoded", "random", "passive")


def _choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"EnvConfig.{name} = {value!r} is not allowed; choose one of {', '.join(map(repr, allowed))}")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Static settings of an HFO environment (hashable; a change means a new compiled program).

    Team sizes follow the HFO launcher (``--offense-agents`` ...). ``obs``: 'high_level',
    'low_level' (HFO's feature sets, spec sections 2-3) or 'pixels'. ``actions``: 'high_level'
    (a discrete table, see ``action_set``), 'mid_level' or 'low_level' (parameterised; HFO's
    client-side conversions), 'dash' / 'kick' / 'move_kick' (continuous) or 'any' (HFO's whole vocabulary
    as (action id, up to 3 parameters), as the HFO facade uses it). ``offense_team`` / ``defense_team``: the scripted players' style.
    """

    name: str = "custom"
    offense_agents: int = 1
    offense_npcs: int = 0
    defense_agents: int = 0
    defense_npcs: int = 0
    agent_play_goalie: bool = False
    obs: str = "high_level"
    obs_subset: str = "none"  # high level only: 'seed001_defense' or 'seed004_14' (features.subset_indices)
    actions: str = "high_level"
    action_set: str = "hfo_offense"
    action_mask: bool = True  # legal-action masks of seed 004 for discrete offense sets
    reward: str = "hfo"
    offense_team: str = "agent2d"
    defense_team: str = "agent2d"
    # HFO quirks (spec hfo.md 3.1): a defense agent's low-level features list no players.
    faithful_defense_low_level: bool = False
    # HFO's first trial reports the pre-kick-off step's success (+1); jaxsoccer reports -1 at the
    # first observation of every trial unless this is set.
    faithful_first_trial_last_action: bool = False
    fullstate: bool = True  # HFO --fullstate; noisy perception is not modelled yet
    deterministic: bool = False  # HFO --deterministic: player/ball/kick/wind randomness off
    trials: int = -1  # HFO --trials: the facade reports SERVER_DOWN after this many (-1 never)
    frames: int = -1  # HFO --frames: likewise for total frames
    seed: int = -1  # HFO --seed: seeds the facade's key (-1: random); the functional API takes keys
    collision_iters: int = 10
    differentiable: bool = False
    # random numbers of the physics noise: 'fast' (a counter-based hash of the step key, see
    # jaxsoccer.sim.fastrng) or 'threefry' (jax.random, several times costlier per step)
    rng: str = "fast"
    # cycles per env step: the agents' action is held for this many server cycles (the Atari DQN's
    # frame skip), stopping at the end of a trial; rewards are summed over the cycles. 1 = HFO.
    action_repeat: int = 1
    # opt-in: a malformed action (see game.actions.sanitise) fails a ``jax.experimental.checkify``
    # check naming the agents and the action instead of becoming no command; run the step under
    # ``checkify.checkify(jax.jit(env.step))`` and call ``err.throw()`` (eager calls raise at once)
    check_actions: bool = False
    # where trials start: 'hfo' (HFO's spawn, spec 1.2) or a spawn hook registered by name
    # (jaxsoccer.register_spawn / make(..., spawn=fn); see jaxsoccer.game.hooks)
    spawn: str = "hfo"
    # what a trial is for: 'hfo' (HFO's statuses) or a skill task of jaxsoccer.game.skill_tasks
    # ('go_to_ball': success, reported as GOAL, when the agent has the ball kickable)
    task: str = "hfo"
    # the scripted agent2d field defenders' off-ball decisions: 'expert' (their own) or a
    # defense-module hook registered by name (game.hooks; its weights in EnvParams.defense_module_params)
    defense_module: str = "expert"
    # the scripted agent2d attacker's shot gate: 'none' (agent2d's rule) or a shot-gate hook
    # registered by name (game.shot_gate; its parameters in EnvParams.shot_gate_params)
    shot_gate: str = "none"
    # the scripted players' and the agents' intercept table (behaviours.context): 'uniform' (one
    # estimate of every player's reach, HFO's kickable distance 1.03 m) or 'librcsc' (librcsc's two:
    # a player's cautious estimate of itself, SelfInterceptV13's control-area margins, and its
    # generous one of the others, PlayerIntercept's whole control area, at most one turn, back
    # dashes within 5 m). Opt-in: it moves policy d's 1v0 goals towards the real server's
    # (README, fidelity) but the scripted 2v2 further from real agent2d's.
    intercept_model: str = "uniform"

    def __post_init__(self):
        for fld in dataclasses.fields(self):
            v = getattr(self, fld.name)
            if fld.type == "bool" and not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"EnvConfig.{fld.name} = {v!r} must be a bool (true or false); a string such as 'no' is not one")
            if fld.type == "int" and (isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer))):
                raise ValueError(f"EnvConfig.{fld.name} = {v!r} must be an integer")
            if fld.type == "str" and not isinstance(v, str):
                raise ValueError(f"EnvConfig.{fld.name} = {v!r} must be a string")
        for f in ("offense_agents", "offense_npcs", "defense_agents", "defense_npcs"):
            v = getattr(self, f)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
                raise ValueError(f"EnvConfig.{f} = {v!r} must be an integer >= 0")
        n_off = self.offense_agents + self.offense_npcs
        n_def = self.defense_agents + self.defense_npcs
        if not 1 <= n_off <= MAX_OFFENSE:
            raise ValueError(f"offense players = offense_agents + offense_npcs = {n_off}; HFO allows 1..{MAX_OFFENSE}")
        if not 0 <= n_def <= MAX_DEFENSE:
            raise ValueError(f"defense players = defense_agents + defense_npcs = {n_def}; HFO allows 0..{MAX_DEFENSE}")
        if self.agent_play_goalie and self.defense_agents < 1:
            raise ValueError("agent_play_goalie = True needs defense_agents >= 1")
        _choice("obs", self.obs, OBS_MODES)
        _choice("task", self.task, ("hfo", "go_to_ball", "shoot_to_goal"))
        _choice("obs_subset", self.obs_subset, ("none", "seed001_defense", "seed004_14"))
        _choice("actions", self.actions, ACTION_MODES)
        for team, value in (("offense_team", self.offense_team), ("defense_team", self.defense_team)):
            # one style for the whole team, or a comma-separated style per scripted player
            parts = [p.strip() for p in str(value).split(",")]
            for p in parts:
                _choice(team, p, NPC_STYLES)
            n_npc = self.offense_npcs if team == "offense_team" else self.defense_npcs
            if len(parts) > 1 and len(parts) != n_npc:
                raise ValueError(
                    f"EnvConfig.{team} = {value!r} lists {len(parts)} styles for {n_npc} scripted player(s); give one style, or one per scripted player"
                )
        if not self.fullstate:
            raise ValueError("EnvConfig.fullstate = False (noisy perception) is not implemented; only HFO's --fullstate perception is")
        _choice("rng", self.rng, ("fast", "threefry"))
        _choice("intercept_model", self.intercept_model, ("uniform", "librcsc"))
        if self.collision_iters < 1:
            raise ValueError(f"EnvConfig.collision_iters = {self.collision_iters} must be >= 1")
        if not isinstance(self.action_repeat, (int, np.integer)) or isinstance(self.action_repeat, bool) or self.action_repeat < 1:
            raise ValueError(f"EnvConfig.action_repeat = {self.action_repeat!r} must be an integer >= 1 (cycles per step)")

    @property
    def num_agents(self) -> int:
        return self.offense_agents + self.defense_agents

    @property
    def num_players(self) -> int:
        return self.offense_agents + self.offense_npcs + self.defense_agents + self.defense_npcs

    def replace(self, **kw) -> "EnvConfig":
        return dataclasses.replace(self, **kw)

    def layout(self) -> "Layout":
        return make_layout(self)


@dataclasses.dataclass(frozen=True)
class Layout:
    """Static description of the player slots (tuples, so it can key compiled functions)."""

    side: Tuple[int, ...]  # +1 offense (left), -1 defense (right)
    unum: Tuple[int, ...]
    goalie: Tuple[bool, ...]
    is_agent: Tuple[bool, ...]
    agent_slots: Tuple[int, ...]  # controlled players, offense agents first (ascending unum)
    npc_slots: Tuple[int, ...]
    offense_slots: Tuple[int, ...]
    defense_slots: Tuple[int, ...]
    goalie_slot: int  # -1 when there is no defense
    intercept_model: str = "uniform"  # EnvConfig.intercept_model

    @property
    def num_players(self) -> int:
        return len(self.side)

    @property
    def num_agents(self) -> int:
        return len(self.agent_slots)

    def arrays(self):
        """(side, unum, goalie, is_agent) as numpy arrays."""
        return (np.array(self.side, np.int32), np.array(self.unum, np.int32), np.array(self.goalie, bool), np.array(self.is_agent, bool))


def make_layout(cfg: EnvConfig) -> Layout:
    n_off = cfg.offense_agents + cfg.offense_npcs
    n_def = cfg.defense_agents + cfg.defense_npcs
    off = list(OFFENSE_UNUMS[:n_off])
    off_agents = set(off[: cfg.offense_agents])
    dfn = list(DEFENSE_UNUMS[:n_def])
    if cfg.agent_play_goalie:
        def_agents = set(sorted(dfn)[: cfg.defense_agents])
    else:
        def_agents = set(sorted(dfn)[n_def - cfg.defense_agents :]) if cfg.defense_agents else set()
    off_sorted = sorted(off)
    def_sorted = sorted(dfn)
    side = [1] * n_off + [-1] * n_def
    unum = off_sorted + def_sorted
    goalie = [False] * n_off + [u == 1 for u in def_sorted]
    is_agent = [u in off_agents for u in off_sorted] + [u in def_agents for u in def_sorted]
    slots = list(range(n_off + n_def))
    agent_slots = tuple(i for i in slots if is_agent[i] and side[i] == 1) + tuple(i for i in slots if is_agent[i] and side[i] == -1)
    return Layout(
        side=tuple(side),
        unum=tuple(unum),
        goalie=tuple(goalie),
        is_agent=tuple(is_agent),
        agent_slots=agent_slots,
        npc_slots=tuple(i for i in slots if not is_agent[i]),
        offense_slots=tuple(range(n_off)),
        defense_slots=tuple(range(n_off, n_off + n_def)),
        goalie_slot=n_off + def_sorted.index(1) if 1 in def_sorted else -1,
        intercept_model=cfg.intercept_model,
    )


@struct.dataclass
class EnvParams:
    """Traced environment parameters (HFO launcher defaults). Lengths in metres, times in cycles.

    ``frames_per_trial`` / ``untouched_time``: HFO's F and U (negative = unlimited).
    ``offense_on_ball``: k > 0 gives the ball to offense player k at reset (k > N_off: random).
    ``ball_x_min`` ... ``ball_y_max``: ball spawn range as fractions of the half length / width.
    ``ball_speed_max``: the skill spawns' rolling ball (``jaxsoccer.game.skill_tasks``; HFO's spawn
    leaves the ball at rest).
    """

    physics: PhysicsParams = struct.field(default_factory=PhysicsParams)
    frames_per_trial: int = 1000
    untouched_time: int = 100
    offense_on_ball: int = 0
    ball_x_min: float = 0.0
    ball_x_max: float = 0.2
    ball_y_min: float = -0.8
    ball_y_max: float = 0.8
    ball_speed_max: float = 0.0  # skill spawns: the ball's initial speed is uniform in [0, this] m/cycle
    defense_module_params: Any = None  # the traced parameters of EnvConfig.defense_module (a pytree)
    shot_gate_params: Any = None  # the traced parameters of EnvConfig.shot_gate (a pytree)

    def __post_init__(self):
        vals = [self.frames_per_trial, self.untouched_time, self.offense_on_ball, self.ball_x_min, self.ball_x_max, self.ball_y_min, self.ball_y_max]
        names = ("frames_per_trial", "untouched_time", "offense_on_ball", "ball_x_min", "ball_x_max", "ball_y_min", "ball_y_max")
        for name, v in zip(names, vals):
            if isinstance(v, (str, bytes)):
                raise ValueError(f"EnvParams.{name} = {v!r} must be a number, not a string")
        if any(isinstance(v, (jax.core.Tracer, bool, np.bool_)) for v in vals):
            return  # traced, or a pytree of flags that JAX builds (e.g. batching masks)
        for name, v, lo, what in (
            ("frames_per_trial", self.frames_per_trial, None, "a whole number of cycles, negative for no limit (HFO's -1); not 0"),
            ("untouched_time", self.untouched_time, None, "a whole number of cycles, negative for no limit (HFO's -1); not 0"),
            ("offense_on_ball", self.offense_on_ball, 0, "0 (nobody), k >= 1 (offense player k), or more than the offense size (random)"),
        ):
            try:
                x = float(np.asarray(v)) if v is not None and np.ndim(v) == 0 else None
            except (TypeError, ValueError):
                x = None  # placeholders JAX puts in a pytree (shapes, sentinels)
            if x is None:
                continue  # vmap axes, batched values or placeholders: the entry points check those
            if not np.isfinite(x) or x != round(x) or (lo is None and x == 0) or (lo is not None and x < lo):
                raise ValueError(f"EnvParams.{name} = {v!r} is not allowed; allowed: {what}")
        bs = self.ball_speed_max
        if not isinstance(bs, jax.core.Tracer) and np.ndim(bs) == 0 and isinstance(bs, (int, float, np.number, np.ndarray)):
            if not (np.isfinite(float(bs)) and float(bs) >= 0):
                raise ValueError(f"EnvParams.ball_speed_max = {bs!r} is not allowed; allowed: a speed >= 0 in m/cycle (0: the ball at rest)")
        try:
            xs = [float(np.asarray(v)) for v in vals[3:]]
        except (TypeError, ValueError):
            return  # batched (vmapped) parameters: checked per element by the caller
        for name, v, lo, hi in (("ball_x_min", xs[0], 0, 1), ("ball_x_max", xs[1], 0, 1), ("ball_y_min", xs[2], -1, 1), ("ball_y_max", xs[3], -1, 1)):
            if not lo <= v <= hi:
                raise ValueError(f"EnvParams.{name} = {v!r} is out of range; allowed: [{lo}, {hi}] (fraction of the half pitch)")
        if xs[0] > xs[1] or xs[2] > xs[3]:
            raise ValueError(f"EnvParams ball spawn range is empty: x [{xs[0]}, {xs[1]}], y [{xs[2]}, {xs[3]}]; min must be <= max")
