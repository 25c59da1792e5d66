"""Environment state pytrees: the physics ``World`` plus the HFO referee's counters, the history
features HFO's observations need, reward memory and episode statistics. Everything is a
fixed-shape array, so states batch with ``jax.vmap`` and trace once under ``jit``.

Index conventions: ``P`` player slots in ``Layout`` order (offense ascending unum, then defense),
``A`` controlled agents in ``Layout.agent_slots`` order. Player indices are slot numbers, -1 = none.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from jaxsoccer.physics import World

# HFO status codes (enum order of HFO's Python API).
IN_GAME, GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS, OUT_OF_TIME, SERVER_DOWN = 0, 1, 2, 3, 4, 5
STATUS_STRINGS = ("InGame", "Goal", "CapturedByDefense", "OutOfBounds", "OutOfTime", "ServerDown")


@struct.dataclass
class EpisodeStats:
    """Per-episode statistics (seed 004's in-depth analysis), reset at every trial start."""

    length: jax.Array  # () int32 cycles of this trial so far
    goals: jax.Array  # (P,) int32 goals credited to each player (the holder when the ball went in)
    passes: jax.Array  # (P,) int32 completed passes made by each player
    assists: jax.Array  # (P,) int32 goals scored by a teammate the player passed to
    last_touch: jax.Array  # () int32 slot of the last player with the ball in kickable range (-1)
    last_kicker: jax.Array  # () int32 slot of the last player whose kick moved the ball (-1)
    pass_from: jax.Array  # () int32 who passed to the current holder (-1: nobody / not a pass)

    @classmethod
    def zeros(cls, num_players: int) -> "EpisodeStats":
        z = jnp.zeros((num_players,), jnp.int32)
        m1 = jnp.asarray(-1, jnp.int32)
        return cls(length=jnp.asarray(0, jnp.int32), goals=z, passes=z, assists=z, last_touch=m1, last_kicker=m1, pass_from=m1)


@struct.dataclass
class RewardMemory:
    """What the shaped rewards need from the previous step (per agent, in metres)."""

    ball_dist: jax.Array  # (A,) agent-ball distance at the previous step
    ball_goal_dist: jax.Array  # (A,) ball-goal distance at the previous step (own attacked goal)
    ball_prox: jax.Array  # (A,) gym-soccer's ball proximity feature at the previous step
    goal_prox: jax.Array  # (A,) gym-soccer's goal proximity
    ball_goal_prox: jax.Array  # (A,) gym-soccer's ball-to-goal distance in proximity units
    kickable_given: jax.Array  # (A,) bool: the first-kickable bonus was paid this episode
    kickable: jax.Array  # (A,) bool: HFO's kickable test at the previous step
    first_step: jax.Array  # () bool: no previous step in this episode yet

    @classmethod
    def zeros(cls, num_agents: int) -> "RewardMemory":
        z = jnp.zeros((num_agents,), jnp.float32)
        return cls(
            ball_dist=z,
            ball_goal_dist=z,
            ball_prox=z,
            goal_prox=z,
            ball_goal_prox=z,
            kickable_given=jnp.zeros((num_agents,), bool),
            kickable=jnp.zeros((num_agents,), bool),
            first_step=jnp.asarray(True),
        )


@struct.dataclass
class EnvState:
    """The whole environment state of one game."""

    world: World
    ball_prev: jax.Array  # (2,) the referee's ball position of the previous analysis (metres)
    take_time: jax.Array  # () int32 defense possession count (capture at >= 2)
    untouched: jax.Array  # () int32 cycles since anyone had the ball within 1.085 m
    holder: jax.Array  # () int32 slot of the last ball holder (-1 at trial start)
    trial_time: jax.Array  # () int32 cycles since the trial started
    trials: jax.Array  # () int32 trials started so far
    last_action_ok: jax.Array  # (A,) bool: success of each agent's previous behaviour (feature)
    first_obs: jax.Array  # () bool: the current observation is the first of its trial
    npc_memory: jax.Array  # (P, 8) float32 per-player scratch: the scripted players' (0-3), the agents' queued intentions (4-7)
    reward_mem: RewardMemory
    stats: EpisodeStats

    @property
    def num_players(self) -> int:
        return self.world.num_players
