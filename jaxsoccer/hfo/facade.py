"""An HFO-API facade over one jaxsoccer environment, so existing HFO agent scripts run with minimal
edits (replace ``from hfo import *`` by ``from jaxsoccer.hfo import *``).

    hfo = HFOEnvironment("1v1")                     # the scenario replaces HFO's launcher flags
    hfo.connectToServer(HIGH_LEVEL_FEATURE_SET, team_name="base_left")
    while True:
        state = hfo.getState()
        hfo.act(DRIBBLE)                            # any HFO action, any level, any step
        status = hfo.step()
        if status == SERVER_DOWN: break

It keeps HFO's calling convention (``act`` then ``step`` returning the status). Timing differs
from HFO in one respect: HFO spends a dead frame and three hidden NOOP cycles at each trial end;
jaxsoccer starts the next trial in the step that ended the previous one, so after a terminal
status the next ``getState()`` is the first observation of the next trial, as in HFO, but the
cycles in between do not exist. ``say`` / ``hear`` carry messages among the facade's own
teammates only (scripted teammates neither speak nor listen).
"""

from __future__ import annotations

import collections

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import registry
from jaxsoccer.game import actions as act
from jaxsoccer.game.actions import (  # HFO's action ids, exported by ``from jaxsoccer.hfo import *``
    CATCH,
    DASH,
    DEFEND_GOAL,
    DRIBBLE,
    DRIBBLE_TO,
    GO_TO_BALL,
    INTERCEPT,
    KICK,
    KICK_TO,
    MARK_PLAYER,
    MOVE,
    MOVE_TO,
    NOOP,
    PASS,
    QUIT,
    REDUCE_ANGLE_TO_GOAL,
    REORIENT,
    SHOOT,
    TACKLE,
    TURN,
)
from jaxsoccer.game.state import STATUS_STRINGS

LOW_LEVEL_FEATURE_SET, HIGH_LEVEL_FEATURE_SET = 0, 1
NUM_HFO_ACTIONS = 20
ACTION_STRINGS = act.ACTION_STRINGS[:NUM_HFO_ACTIONS]
IN_GAME, GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS, OUT_OF_TIME, SERVER_DOWN = range(6)
NUM_GAME_STATUS_STATES = 6
STATUS_STRINGS = STATUS_STRINGS
RIGHT, NEUTRAL, LEFT = -1, 0, 1
Player = collections.namedtuple("Player", ["side", "unum"])


def numParams(action_type: int) -> int:
    """Number of parameters HFO's ``act`` expects for an action."""
    if not 0 <= int(action_type) < NUM_HFO_ACTIONS:
        raise ValueError(f"action type {action_type} out of range; allowed 0..{NUM_HFO_ACTIONS - 1}")
    return act.NUM_PARAMS.get(int(action_type), 0)


class HFOEnvironment:
    """One controlled player in a jaxsoccer game, driven through HFO's Python API."""

    def __init__(self, scenario: str = "1v0", seed: int = 0, **overrides):
        self._scenario = scenario
        self._overrides = overrides
        self._seed = seed
        self._env = None
        self._messages = []

    def connectToServer(
        self,
        feature_set=LOW_LEVEL_FEATURE_SET,
        config_dir="",
        server_port=6000,
        server_addr="localhost",
        team_name="base_left",
        play_goalie=False,
        record_dir="",
    ):
        """Bind this handle to the scenario's controlled player. ``team_name`` ending in ``_left``
        plays offense, ``_right`` defense; port, address, config and record dirs are ignored."""

        if feature_set not in (LOW_LEVEL_FEATURE_SET, HIGH_LEVEL_FEATURE_SET):
            raise ValueError(f"feature_set = {feature_set!r}; use LOW_LEVEL_FEATURE_SET (0) or HIGH_LEVEL_FEATURE_SET (1)")
        obs = "low_level" if feature_set == LOW_LEVEL_FEATURE_SET else "high_level"
        env, params = registry.make(self._scenario, obs=obs, actions="any", **self._overrides)
        offense = not str(team_name).endswith("_right")
        if offense and env.cfg.offense_agents < 1:
            raise ValueError(f"scenario {self._scenario!r} has no controlled offense player for team {team_name!r}")
        if not offense and env.cfg.defense_agents < 1:
            raise ValueError(f"scenario {self._scenario!r} has no controlled defense player for team {team_name!r}")
        if env.num_agents != 1:
            raise ValueError(f"the HFO facade drives one player; scenario {self._scenario!r} has {env.num_agents} controlled players")
        if play_goalie and not env.cfg.agent_play_goalie:
            env, params = registry.make(self._scenario, obs=obs, actions="any", agent_play_goalie=True, **self._overrides)
        self._env, self._params = env, params
        self._key = jax.random.PRNGKey(self._seed if env.cfg.seed < 0 else env.cfg.seed)
        self._key, k = jax.random.split(self._key)
        self._step = jax.jit(env.step)
        self._obs, self._state = jax.jit(env.reset)(k, params)
        self._action = (NOOP, np.zeros(3, np.float32))
        self._trials, self._frames, self._down = 0, 0, False
        self._last_status = IN_GAME

    def _need(self):
        if self._env is None:
            raise RuntimeError("call connectToServer() first")

    def getStateSize(self) -> int:
        self._need()
        return int(self._obs.shape[-1])

    def getState(self, state_data=None):
        """The current feature vector (float32); fills ``state_data`` in place when given."""
        self._need()
        v = np.asarray(self._obs[0], np.float32)
        if state_data is not None:
            state_data[...] = v
            return state_data
        return v.copy()

    def act(self, action_type, *params):
        """Record the action for the next ``step``; the number of params must match ``numParams``."""
        self._need()
        n = numParams(action_type)
        if len(params) != n:
            raise ValueError(f"{ACTION_STRINGS[action_type]} takes {n} parameter(s), got {len(params)}")
        q = np.zeros(3, np.float32)
        q[:n] = np.asarray(params, np.float32)
        self._action = (int(action_type), q)

    def step(self) -> int:
        """Advance one cycle; returns the status reached. QUIT or an exhausted trials / frames budget
        returns SERVER_DOWN."""
        self._need()
        a, q = self._action
        if self._down or a == QUIT:
            self._down = True
            return SERVER_DOWN
        self._key, k = jax.random.split(self._key)
        action = (jnp.asarray([a], jnp.int32), jnp.asarray(q[None, :]))
        self._obs, self._state, _, term, trunc, info = self._step(k, self._state, action, self._params)
        self._action = (NOOP, np.zeros(3, np.float32))
        status = int(info["status"])
        self._frames += 1
        if status != IN_GAME:
            self._trials += 1
        cfg = self._env.cfg
        if (cfg.trials >= 0 and self._trials >= cfg.trials) or (cfg.frames >= 0 and self._frames >= cfg.frames):
            self._down = True
        self._last_status = status
        self._messages, self._heard = [], list(self._messages)
        return status

    def say(self, message: str):
        self._messages.append(str(message)[:1000])

    def hear(self) -> str:
        return " ".join(getattr(self, "_heard", []))

    def playerOnBall(self) -> Player:
        """Side and unum of the last ball holder (NEUTRAL, -1 at trial start)."""
        self._need()
        h = int(self._state.holder)
        if h < 0:
            return Player(NEUTRAL, -1)
        lay = self._env.layout
        return Player(LEFT if lay.side[h] > 0 else RIGHT, lay.unum[h])

    def getUnum(self) -> int:
        self._need()
        return self._env.layout.unum[self._env.layout.agent_slots[0]]

    def getNumTeammates(self) -> int:
        self._need()
        lay = self._env.layout
        me = lay.agent_slots[0]
        return sum(1 for s in lay.side if s == lay.side[me]) - 1

    def getNumOpponents(self) -> int:
        self._need()
        lay = self._env.layout
        me = lay.agent_slots[0]
        return sum(1 for s in lay.side if s != lay.side[me])

    def actionToString(self, a) -> str:
        return ACTION_STRINGS[int(a)]

    def statusToString(self, s) -> str:
        return STATUS_STRINGS[int(s)]


__all__ = [
    "HFOEnvironment",
    "Player",
    "numParams",
    "LOW_LEVEL_FEATURE_SET",
    "HIGH_LEVEL_FEATURE_SET",
    "NUM_HFO_ACTIONS",
    "ACTION_STRINGS",
    "NUM_GAME_STATUS_STATES",
    "STATUS_STRINGS",
    "RIGHT",
    "NEUTRAL",
    "LEFT",
    "DASH",
    "TURN",
    "TACKLE",
    "KICK",
    "KICK_TO",
    "MOVE_TO",
    "DRIBBLE_TO",
    "INTERCEPT",
    "MOVE",
    "SHOOT",
    "PASS",
    "DRIBBLE",
    "CATCH",
    "NOOP",
    "QUIT",
    "REDUCE_ANGLE_TO_GOAL",
    "MARK_PLAYER",
    "DEFEND_GOAL",
    "GO_TO_BALL",
    "REORIENT",
    "IN_GAME",
    "GOAL",
    "CAPTURED_BY_DEFENSE",
    "OUT_OF_BOUNDS",
    "OUT_OF_TIME",
    "SERVER_DOWN",
]
