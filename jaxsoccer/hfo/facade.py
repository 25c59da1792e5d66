"""HFO's agent API over jaxsoccer, so HFO agent scripts run with only their import changed
(``from hfo import *`` -> ``from jaxsoccer.hfo import *``).

As with HFO, start a game with the launcher's flags, then connect the agents (one process each,
or threads):

    python -m jaxsoccer.hfo_server --offense-agents 1 --defense-npcs 1 --trials 20 &

    hfo = HFOEnvironment()
    hfo.connectToServer(HIGH_LEVEL_FEATURE_SET, 'bin/teams/base/config/formations-dt', 6000,
                        'localhost', 'base_left', False)
    while True:
        state = hfo.getState()
        hfo.act(DRIBBLE)                            # any HFO action, any level, any step
        status = hfo.step()
        if status == SERVER_DOWN: break

``HFOEnvironment("1v1")`` (a scenario name, and any ``make`` overrides) instead plays a private
single-agent game in this process, with no server. HFO's calling convention holds: ``act`` sets the
action until the next ``act`` (``step`` repeats it), ``step`` returns the status reached, ``say``
reaches the teammate agents with the next state and ``hear`` returns one teammate's message of the
last cycle ('' when none). Timing differs from HFO in one respect: HFO spends a dead frame and
three hidden NOOP cycles at each trial end; jaxsoccer starts the next trial in the step that ended
the previous one, so after a terminal status the next ``getState()`` is the first observation of
the next trial, as in HFO, but the cycles in between do not exist.
"""

from __future__ import annotations

import collections
import os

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
from jaxsoccer.hfo import protocol
from jaxsoccer.hfo.protocol import HIGH_LEVEL_FEATURE_SET, LOW_LEVEL_FEATURE_SET, NUM_HFO_ACTIONS

ACTION_STRINGS = act.ACTION_STRINGS[:NUM_HFO_ACTIONS]
IN_GAME, GOAL, CAPTURED_BY_DEFENSE, OUT_OF_BOUNDS, OUT_OF_TIME, SERVER_DOWN = range(6)
assert SERVER_DOWN == protocol.SERVER_DOWN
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
    """One controlled player in an HFO game, driven through HFO's Python API: a game served by
    ``python -m jaxsoccer.hfo_server`` (no arguments, as HFO's own class), or with a scenario
    name a private single-agent game in this process (``seed``: its randomness, random when None;
    other keywords: ``jaxsoccer.make`` overrides)."""

    def __init__(self, scenario: str = None, seed: int = None, **overrides):
        if scenario is None and (seed is not None or overrides):
            raise ValueError(
                "seed and make() overrides belong to an in-process game: HFOEnvironment('1v1', seed=0); a served game takes them as hfo_server flags"
            )
        self._scenario = scenario
        self._overrides = overrides
        self.seed = int.from_bytes(os.urandom(4), "little") >> 1 if seed is None else int(seed)
        self._env = None
        self._remote = None
        self._say, self._heard = "", ""

    def connectToServer(
        self,
        feature_set=LOW_LEVEL_FEATURE_SET,
        config_dir="bin/teams/base/config/formations-dt",
        server_port=protocol.DEFAULT_PORT,
        server_addr="localhost",
        team_name="base_left",
        play_goalie=False,
        record_dir="",
    ):
        """Join the game: ``team_name`` ending in ``_left`` plays offense, ``_right`` defense
        (``play_goalie``: the defense agent that keeps goal). Without a scenario this connects to
        the server at ``server_addr:server_port`` and returns when the game starts (every agent
        connected); ``config_dir`` and ``record_dir`` are accepted and unused (the server's
        ``--record`` writes the trials)."""
        if feature_set not in (LOW_LEVEL_FEATURE_SET, HIGH_LEVEL_FEATURE_SET):
            raise ValueError(f"feature_set = {feature_set!r}; use LOW_LEVEL_FEATURE_SET (0) or HIGH_LEVEL_FEATURE_SET (1)")
        if self._env is not None or self._remote is not None:
            raise RuntimeError("this HFOEnvironment is already connected; make another one for another player")
        if self._scenario is None:
            return self._connect_remote(feature_set, server_port, server_addr, team_name, play_goalie)
        obs = "low_level" if feature_set == LOW_LEVEL_FEATURE_SET else "high_level"
        env, params = registry.make(self._scenario, obs=obs, actions="any", **self._overrides)
        offense = not str(team_name).endswith("_right")
        if offense and env.cfg.offense_agents < 1:
            raise ValueError(f"scenario {self._scenario!r} has no controlled offense player for team {team_name!r}")
        if not offense and env.cfg.defense_agents < 1:
            raise ValueError(
                f"scenario {self._scenario!r} has no controlled defense player for team {team_name!r} "
                f"(a defense scenario, e.g. 'defense_1v2', or the server: python -m jaxsoccer.hfo_server --defense-agents 1 ...)"
            )
        if env.num_agents != 1:
            raise ValueError(
                f"an in-process game drives one player; scenario {self._scenario!r} has {env.num_agents} controlled players: "
                f"serve it with python -m jaxsoccer.hfo_server and connect one HFOEnvironment() per player"
            )
        if play_goalie and not env.cfg.agent_play_goalie:
            env, params = registry.make(self._scenario, obs=obs, actions="any", agent_play_goalie=True, **self._overrides)
        self._env, self._params = env, params
        self._key = jax.random.PRNGKey(self.seed if env.cfg.seed < 0 else env.cfg.seed)
        self._key, k = jax.random.split(self._key)
        self._step = jax.jit(env.step)
        self._obs, self._state = jax.jit(env.reset)(k, params)
        self._features = np.asarray(self._obs[0], np.float32)
        self._action = (NOOP, np.zeros(3, np.float32))
        self._trials, self._frames, self._down = 0, 0, False
        lay, me = env.layout, env.layout.agent_slots[0]
        self._unum = int(lay.unum[me])
        self._teammates = sum(1 for s in lay.side if s == lay.side[me]) - 1
        self._opponents = sum(1 for s in lay.side if s != lay.side[me])
        self._on_ball = Player(NEUTRAL, -1)

    def _connect_remote(self, feature_set, port, addr, team_name, play_goalie):
        ch = protocol.open_channel(addr, port)
        ch.send({"op": "connect", "feature_set": int(feature_set), "team": str(team_name), "goalie": bool(play_goalie)})
        welcome = ch.recv()
        if welcome is None:
            ch.close()
            raise ConnectionError(f"the server at {addr}:{port} closed the connection before the game started")
        if welcome.get("op") == "error":
            ch.close()
            raise ValueError(f"the server at {addr}:{port} refused this agent: {welcome.get('message')}")
        self._remote = ch
        self._unum, self._teammates, self._opponents = welcome["unum"], welcome["teammates"], welcome["opponents"]
        self._state_size = welcome["state_size"]
        self._action = (NOOP, np.zeros(3, np.float32))
        self._down = False
        self._take(ch.recv())  # the first state: the game has started

    def _take(self, msg) -> int:
        if msg is None or msg.get("status", SERVER_DOWN) == SERVER_DOWN:
            self._down = True
            if self._remote is not None:
                self._remote.close()
            return SERVER_DOWN
        self._features = np.asarray(msg["features"], np.float32)
        side, unum = msg["on_ball"]
        self._on_ball = Player(side, unum)
        self._heard = msg.get("hear", "")
        return int(msg["status"])

    def _need(self):
        if self._env is None and self._remote is None:
            raise RuntimeError("call connectToServer() first")

    def getStateSize(self) -> int:
        self._need()
        return int(self._features.shape[-1]) if self._remote is None or self._features.size else self._state_size

    def getState(self, state_data=None):
        """The current feature vector (float32); fills ``state_data`` in place when given."""
        self._need()
        if state_data is not None:
            state_data[...] = self._features
            return state_data
        return self._features.copy()

    def act(self, action_type, *params):
        """Set the action every following ``step`` executes, until the next ``act`` (as HFO does);
        the number of params must match ``numParams``."""
        self._need()
        n = numParams(action_type)
        if len(params) != n:
            raise ValueError(f"{ACTION_STRINGS[action_type]} takes {n} parameter(s), got {len(params)}")
        q = np.zeros(3, np.float32)
        q[:n] = np.asarray(params, np.float32)
        self._action = (int(action_type), q)

    def step(self) -> int:
        """Advance one cycle; returns the status reached. QUIT, the end of the server's trials /
        frames or a dropped server returns SERVER_DOWN."""
        self._need()
        a, q = self._action
        if self._down:
            return SERVER_DOWN
        if self._remote is not None:
            say, self._say = self._say, ""
            try:
                self._remote.send({"op": "act", "action": a, "params": q.tolist(), "say": say})
            except OSError:
                return self._take(None)
            return self._take(None if a == QUIT else self._remote.recv())
        if a == QUIT:
            self._down = True
            return SERVER_DOWN
        self._key, k = jax.random.split(self._key)
        action = (jnp.asarray([a], jnp.int32), jnp.asarray(q[None, :]))
        self._obs, self._state, _, term, trunc, info = self._step(k, self._state, action, self._params)
        self._features = np.asarray(self._obs[0], np.float32)
        status = int(info["status"])
        self._frames += 1
        if status != IN_GAME:
            self._trials += 1
        cfg = self._env.cfg
        if (cfg.trials >= 0 and self._trials >= cfg.trials) or (cfg.frames >= 0 and self._frames >= cfg.frames):
            self._down = True
        h = int(self._state.holder)
        lay = self._env.layout
        self._on_ball = Player(NEUTRAL, -1) if h < 0 else Player(LEFT if lay.side[h] > 0 else RIGHT, int(lay.unum[h]))
        self._say = ""  # an in-process game has no teammate agents to hear it
        return status

    def say(self, message: str):
        """Send ``message`` to the teammate agents with the next ``step`` (the last ``say`` before a
        step wins; the server cuts it to ``--message-size`` characters)."""
        self._say = str(message)

    def hear(self) -> str:
        """A teammate agent's message said in the last cycle ('' when none)."""
        return self._heard

    def playerOnBall(self) -> Player:
        """Side and unum of the last ball holder (NEUTRAL, -1 at trial start)."""
        self._need()
        return self._on_ball

    def getUnum(self) -> int:
        self._need()
        return self._unum

    def getNumTeammates(self) -> int:
        self._need()
        return self._teammates

    def getNumOpponents(self) -> int:
        self._need()
        return self._opponents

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
