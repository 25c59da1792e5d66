"""HFO's launcher re-done over jaxsoccer: ``python -m jaxsoccer.hfo_server`` takes ``bin/HFO``'s
flags, serves one game on a local port and steps it when every controlled player has acted (HFO's
synchronous mode); agents connect with ``HFOEnvironment().connectToServer(...)`` exactly as they
connect to HFO.

    python -m jaxsoccer.hfo_server --offense-agents 2 --defense-npcs 1 --trials 20 --headless &
    python example/high_level_random_agent.py &     # HFO's example agents, import changed
    python example/high_level_random_agent.py

Agents are given the controlled players in the order they connect: ``base_left`` (a team name
ending in ``_left``) takes the next offense agent, ``base_right`` the next defense agent (the
goalie first when ``--agent-play-goalie`` and ``play_goalie=True``). The game starts when all
``--offense-agents + --defense-agents`` have connected (at once with none: an all-NPC game). Each
agent may ask for either feature set. ``say`` reaches the speaker's teammate agents with the next
state (one cycle later, as in rcssserver), one message per cycle and player, at most
``--message-size`` characters; scripted players neither speak nor listen. The server ends after
``--trials`` trials or ``--frames`` frames (the agents' next ``step()`` returns SERVER_DOWN), when
an agent sends QUIT or drops its connection, or on Ctrl-C.

What differs from HFO: perception is always full state (``--fullstate``; without it HFO's noisy
perception would apply, which jaxsoccer does not model: the server says so and plays full state);
``--no-sync`` is accepted and ignored (always synchronous); there is no monitor (``--headless`` is
implied) and no rcssserver log: ``--record`` writes each trial's states to ``--log-dir`` as
``trial_NNNNN.npz`` (``python -m jaxsoccer.viz --replay FILE ... --out trial.gif`` draws them);
HFO's three hidden NOOP cycles between trials do not exist (the next trial starts in the step that
ended the last).
"""

from __future__ import annotations

import argparse
import os
import socket
import sys
from typing import List, Optional

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import registry
from jaxsoccer.game.actions import NOOP, QUIT
from jaxsoccer.game.params import MAX_DEFENSE, MAX_OFFENSE, NPC_STYLES, EnvConfig
from jaxsoccer.game.state import IN_GAME, STATUS_STRINGS
from jaxsoccer.hfo.protocol import DEFAULT_PORT, NUM_HFO_ACTIONS, SERVER_DOWN, Channel
from jaxsoccer.hfo.protocol import HIGH_LEVEL_FEATURE_SET as HIGH_LEVEL
from jaxsoccer.hfo.protocol import LOW_LEVEL_FEATURE_SET as LOW_LEVEL
from jaxsoccer.hfo.replay import save_replay
from jaxsoccer.util import compile_cache, trace_cache

TEAMS = {"base": "agent2d"}  # HFO's team binaries that have a jaxsoccer style (agent2d is HFO's 'base')


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m jaxsoccer.hfo_server", description="Start a Half Field Offense game for HFO agents (bin/HFO's flags).", allow_abbrev=False
    )
    a = p.add_argument
    a("--headless", action="store_true", help="accepted (there is no monitor)")
    a("--trials", type=int, default=-1, help="number of trials to run; negative: unlimited (default -1)")
    a("--frames", type=int, default=-1, help="number of frames to run for; negative: unlimited (default -1)")
    a("--frames-per-trial", type=int, default=1000, help="max frames per trial; negative: unlimited (default 1000)")
    a("--untouched-time", type=int, default=100, help="end a trial when the ball is untouched this long; negative: unlimited (default 100)")
    a("--offense-agents", type=int, default=0, help="controlled offense players (default 0)")
    a("--defense-agents", type=int, default=0, help="controlled defense players (default 0)")
    a("--offense-npcs", type=int, default=0, help="scripted offense players (default 0)")
    a("--defense-npcs", type=int, default=0, help="scripted defense players (default 0)")
    a("--agent-play-goalie", action="store_true", help="a defense agent plays goalie")
    styles = ", ".join(sorted(set(TEAMS) | set(NPC_STYLES)))
    a("--offense-team", default="base", help=f"scripted offense style: {styles} (base = agent2d; default base)")
    a("--defense-team", default="base", help=f"scripted defense style: {styles} (default base)")
    a("--no-sync", action="store_true", help="accepted; the game is always synchronous")
    a("--port", type=int, default=DEFAULT_PORT, help=f"the agents' port (default {DEFAULT_PORT})")
    a("--no-logging", action="store_true", help="accepted (there is no rcssserver log)")
    a("--hfo-logging", action="store_true", help="accepted (trial results are printed)")
    a("--log-dir", default="log/", help="where --record writes (default log/)")
    a("--record", action="store_true", help="write each trial's states to --log-dir/trial_NNNNN.npz")
    a("--offense-on-ball", type=int, default=0, help="offense unum given the ball; above the team size: random; <= 0: none")
    a("--fullstate", action="store_true", help="full-state perception (jaxsoccer's only perception)")
    a("--seed", type=int, default=-1, help="seed of the game's randomness; negative: random (printed)")
    a("--message-size", type=int, default=1000, help="longest say() message in characters (default 1000)")
    a("--ball-x-min", type=float, default=0.0, help="ball initial x, min, in [0, 1] (default 0)")
    a("--ball-x-max", type=float, default=0.2, help="ball initial x, max (default 0.2)")
    a("--ball-y-min", type=float, default=-0.8, help="ball initial y, min, in [-1, 1] (default -0.8)")
    a("--ball-y-max", type=float, default=0.8, help="ball initial y, max (default 0.8)")
    a("--verbose", action="store_true", help="print every agent's connection and each trial's end")
    a("--deterministic", action="store_true", help="no player / ball / kick randomness")
    a("--host", default="localhost", help="address to listen on (default localhost)")
    return p


def _style(p: argparse.ArgumentParser, flag: str, value: str) -> str:
    if value in TEAMS:
        return TEAMS[value]
    if value in NPC_STYLES:
        return value
    p.error(f"{flag} {value!r}: unknown team; allowed: {', '.join(sorted(set(TEAMS) | set(NPC_STYLES)))}")


def game_config(args: argparse.Namespace, p: Optional[argparse.ArgumentParser] = None):
    """``(EnvConfig, EnvParams overrides, seed)`` of the launcher flags, checked as ``bin/HFO`` does."""
    p = p or build_parser()
    for flag, v, hi in (
        ("--offense-agents", args.offense_agents, MAX_OFFENSE),
        ("--offense-npcs", args.offense_npcs, MAX_OFFENSE),
        ("--defense-agents", args.defense_agents, MAX_DEFENSE),
        ("--defense-npcs", args.defense_npcs, MAX_DEFENSE),
    ):
        if not 0 <= v <= hi:
            p.error(f"argument {flag}: invalid choice: {v} (choose from 0..{hi})")
    n_off, n_def = args.offense_agents + args.offense_npcs, args.defense_agents + args.defense_npcs
    if not 1 <= n_off <= MAX_OFFENSE:
        p.error(f"offense players (--offense-agents + --offense-npcs) = {n_off}; allowed 1..{MAX_OFFENSE}")
    if not 0 <= n_def <= MAX_DEFENSE:
        p.error(f"defense players (--defense-agents + --defense-npcs) = {n_def}; allowed 0..{MAX_DEFENSE}")
    if args.agent_play_goalie and args.defense_agents <= 0:
        p.error("--agent-play-goalie needs --defense-agents >= 1")
    if args.message_size < 0:
        p.error(f"--message-size {args.message_size} must be >= 0")
    if not 0 < args.port < 65536:
        p.error(f"--port {args.port} must be in 1..65535")
    seed = args.seed if args.seed >= 0 else int.from_bytes(os.urandom(4), "little") >> 1
    cfg = EnvConfig(
        name=f"{n_off}v{n_def}",
        offense_agents=args.offense_agents,
        offense_npcs=args.offense_npcs,
        defense_agents=args.defense_agents,
        defense_npcs=args.defense_npcs,
        agent_play_goalie=args.agent_play_goalie,
        obs="high_level",
        actions="any",
        action_mask=False,
        offense_team=_style(p, "--offense-team", args.offense_team),
        defense_team=_style(p, "--defense-team", args.defense_team),
        deterministic=args.deterministic,
        trials=args.trials,
        frames=args.frames,
        seed=seed,
    )
    over = dict(
        frames_per_trial=args.frames_per_trial,
        untouched_time=args.untouched_time,
        offense_on_ball=args.offense_on_ball,
        ball_x_min=args.ball_x_min,
        ball_x_max=args.ball_x_max,
        ball_y_min=args.ball_y_min,
        ball_y_max=args.ball_y_max,
    )
    return cfg, over, seed


class _Agent:
    """A connected agent: its channel, controlled-player index and feature set."""

    def __init__(self, channel: Channel, index: int, feature_set: int, team: str):
        self.channel, self.index, self.feature_set, self.team = channel, index, feature_set, team
        self.say = ""
        self.acted = False  # its act of this cycle has been read


class HFOServer:
    """One game served to HFO agents over a local socket (see the module docstring)."""

    def __init__(
        self,
        cfg: EnvConfig,
        overrides: dict,
        seed: int,
        *,
        port: int = DEFAULT_PORT,
        host: str = "localhost",
        record_dir: Optional[str] = None,
        message_size: int = 1000,
        verbose: bool = False,
        out=None,
    ):
        self.cfg, self.seed, self.port, self.host = cfg, seed, port, host
        self.record_dir, self.message_size, self.verbose = record_dir, message_size, verbose
        self.out = out or sys.stdout
        self.env, self.params = registry.make(cfg, **overrides)
        self.low_env, _ = registry.make(cfg.replace(obs="low_level"), **overrides)
        lay = self.env.layout
        self.slots = list(lay.agent_slots)
        self.offense_free = [i for i, s in enumerate(self.slots) if lay.side[s] > 0]
        defense = [i for i, s in enumerate(self.slots) if lay.side[s] < 0]
        self.goalie_free = [i for i in defense if lay.goalie[self.slots[i]]]
        self.defense_free = [i for i in defense if not lay.goalie[self.slots[i]]]
        self.agents: List[_Agent] = []
        self.trials = self.frames = 0
        self.counts = {s: 0 for s in STATUS_STRINGS[1:5]}

    def _print(self, *a):
        print(*a, file=self.out, flush=True)

    # -- connecting ----------------------------------------------------------------------------
    def _assign(self, msg: dict):
        """The controlled-player index for a connect message, or an error message."""
        team, goalie, fs = str(msg.get("team", "")), bool(msg.get("goalie", False)), msg.get("feature_set")
        if fs not in (LOW_LEVEL, HIGH_LEVEL):
            return f"feature_set = {fs!r}; use LOW_LEVEL_FEATURE_SET (0) or HIGH_LEVEL_FEATURE_SET (1)"
        if team.endswith("_left"):
            if goalie:
                return "play_goalie=True needs a defense team name (ending in '_right'), as in HFO"
            free, what = self.offense_free, f"{self.cfg.offense_agents} offense agent(s) (--offense-agents)"
        elif team.endswith("_right"):
            if goalie and not self.cfg.agent_play_goalie:
                return "play_goalie=True but the server was started without --agent-play-goalie"
            free = self.goalie_free if goalie else self.defense_free
            what = (
                "the goalie agent (--agent-play-goalie)"
                if goalie
                else f"{self.cfg.defense_agents - int(self.cfg.agent_play_goalie)} non-goalie defense agent(s) (--defense-agents)"
            )
        else:
            return f"team_name {team!r}: use 'base_left' (offense) or 'base_right' (defense)"
        if not free:
            return f"no free player for team {team!r}: the server has {what}, all taken"
        return free.pop(0)

    def _accept_all(self, listener: socket.socket) -> None:
        while len(self.agents) < len(self.slots):
            sock, _ = listener.accept()
            ch = Channel(sock)
            msg = ch.recv()
            if not msg or msg.get("op") != "connect":
                ch.close()
                continue
            idx = self._assign(msg)
            if isinstance(idx, str):
                ch.send({"op": "error", "message": idx})
                ch.close()
                continue
            lay, me = self.env.layout, self.slots[idx]
            ch.send(
                {
                    "op": "welcome",
                    "unum": int(lay.unum[me]),
                    "teammates": sum(1 for s in lay.side if s == lay.side[me]) - 1,
                    "opponents": sum(1 for s in lay.side if s != lay.side[me]),
                    "state_size": int(self._env_for(msg["feature_set"]).observation_space(self.params).shape[-1]),
                }
            )
            self.agents.append(_Agent(ch, idx, msg["feature_set"], msg["team"]))
            if self.verbose:
                self._print(f"agent {len(self.agents)}/{len(self.slots)} connected: {msg['team']} unum {lay.unum[me]}")

    def _env_for(self, feature_set):
        return self.env if feature_set == HIGH_LEVEL else self.low_env

    # -- playing -------------------------------------------------------------------------------
    def _send_states(self, obs_hi, obs_lo, status: int, state) -> None:
        h = int(state.holder)
        lay = self.env.layout
        on_ball = [0, -1] if h < 0 else [1 if lay.side[h] > 0 else -1, int(lay.unum[h])]
        for ag in self.agents:
            obs = obs_hi if ag.feature_set == HIGH_LEVEL else obs_lo
            hear = ""
            for other in self.agents:  # one message heard per cycle: the first teammate's
                if other is not ag and other.say and lay.side[self.slots[other.index]] == lay.side[self.slots[ag.index]]:
                    hear = other.say
                    break
            ag.channel.send({"op": "state", "features": obs[ag.index].tolist(), "status": status, "on_ball": on_ball, "hear": hear})

    def _collect(self):
        """Every agent's action, or None when one quit or dropped."""
        A = len(self.slots)
        ids, prm = np.full((A,), NOOP, np.int32), np.zeros((A, 3), np.float32)
        for ag in self.agents:
            msg = ag.channel.recv()
            ag.acted = True
            if not msg or msg.get("op") != "act" or int(msg.get("action", QUIT)) == QUIT:
                return None
            a = int(msg["action"])
            if not 0 <= a < NUM_HFO_ACTIONS:
                self._print(f"agent unum {self.env.layout.unum[self.slots[ag.index]]} sent action {a}; HFO's actions are 0..{NUM_HFO_ACTIONS - 1}")
                return None
            ids[ag.index] = a
            q = np.asarray(msg.get("params", []), np.float32)[:3]
            prm[ag.index, : q.shape[0]] = q
            ag.say = str(msg.get("say", ""))[: self.message_size]
        for ag in self.agents:
            ag.acted = False  # a whole cycle read: the next act is the pending one
        return ids, prm

    def _record(self, states, statuses) -> None:
        if not self.record_dir or not states:
            return
        path = os.path.join(self.record_dir, f"trial_{self.trials:05d}.npz")
        save_replay(path, self.cfg, states, statuses)

    def _over(self) -> bool:
        return (self.cfg.trials >= 0 and self.trials >= self.cfg.trials) or (self.cfg.frames >= 0 and self.frames >= self.cfg.frames)

    def play(self) -> None:
        # through the trace cache (on with the compilation cache): a second start of the same
        # scenario loads its programs instead of tracing them
        program = lambda name, env, fn: trace_cache.cached(fn, key=f"jaxsoccer.hfo.server|{name}|{env.cfg!r}")
        step_env, next_trial = program("step_env", self.env, self.env.step_env), program("next_trial", self.env, self.env.next_trial)
        observe_low = program("observe", self.low_env, self.low_env.observe)
        need_low = any(a.feature_set == LOW_LEVEL for a in self.agents)
        key = jax.random.PRNGKey(self.seed)
        key, k = jax.random.split(key)
        obs, state = program("reset", self.env, self.env.reset)(k, self.params)
        states, statuses = [jax.device_get(state)], [IN_GAME]
        status = IN_GAME
        while True:
            self._send_states(np.asarray(obs), np.asarray(observe_low(state, self.params)) if need_low else None, status, state)
            if self._over():
                break
            action = self._collect()
            if action is None:
                self._print("an agent quit or disconnected: the server goes down")
                break
            key, k = jax.random.split(key)
            k_step, k_reset = jax.random.split(k)  # env.step's split: step_env + next_trial is env.step
            obs, state, _, _, _, info = step_env(k_step, state, (jnp.asarray(action[0]), jnp.asarray(action[1])), self.params)
            status = int(info["status"])
            self.frames += 1
            if self.record_dir:
                states.append(jax.device_get(state))
                statuses.append(status)
            if status != IN_GAME:
                self.trials += 1
                self.counts[STATUS_STRINGS[status]] += 1
                if self.verbose:
                    self._print(f"EndOfTrial: {self.trials} / {self.cfg.trials} {self.frames} {STATUS_STRINGS[status]}")
                self._record(states, statuses)
                state, obs = next_trial(k_reset, state, self.params)
                states, statuses = [jax.device_get(state)], [IN_GAME]
        for ag in self.agents:  # the answer to the pending step(): SERVER_DOWN
            try:
                if not ag.acted:
                    ag.channel.recv()
                ag.channel.send({"op": "state", "features": [], "status": SERVER_DOWN, "on_ball": [0, -1], "hear": ""})
            except OSError:
                pass
            ag.channel.close()

    def serve(self) -> dict:
        """Listen, wait for the agents, play until the end; returns the trial counts."""
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            listener.bind((self.host, self.port))
        except OSError as e:
            raise SystemExit(f"cannot listen on {self.host}:{self.port} ({e.strerror}); another server may be running there: pick another --port") from None
        listener.listen(16)
        self._print(
            f"jaxsoccer HFO server: {self.cfg.name} ({self.cfg.offense_agents} offense / {self.cfg.defense_agents} defense agent(s), "
            f"{self.cfg.offense_npcs} / {self.cfg.defense_npcs} scripted), port {self.port}, seed {self.seed}, trials {self.cfg.trials}; "
            f"waiting for {len(self.slots)} agent(s)"
        )
        try:
            self._accept_all(listener)
            self.play()
        finally:
            listener.close()
        total = max(1, self.trials)
        summary = {"trials": self.trials, "frames": self.frames, **self.counts}
        self._print(
            f"TotalFrames = {self.frames}, Trials = {self.trials}, Goals = {self.counts['Goal']} ({self.counts['Goal'] / total:.1%}), "
            f"Captured = {self.counts['CapturedByDefense']}, OutOfBounds = {self.counts['OutOfBounds']}, OutOfTime = {self.counts['OutOfTime']}"
        )
        return summary


def main(argv: Optional[List[str]] = None) -> int:
    p = build_parser()
    args = p.parse_args(argv)
    cfg, over, seed = game_config(args, p)
    compile_cache.enable()  # JAX's persistent compilation cache (JAXSOCCER_COMPILATION_CACHE=0: off)
    if not args.fullstate:
        print("note: jaxsoccer perceives in full state only (HFO's --fullstate); HFO's noisy perception is not modelled", flush=True)
    if args.no_sync:
        print("note: --no-sync ignored: the game steps when every agent has acted (HFO's synchronous mode)", flush=True)
    try:
        server = HFOServer(
            cfg,
            over,
            seed,
            port=args.port,
            host=args.host,
            record_dir=args.log_dir if args.record else None,
            message_size=args.message_size,
            verbose=args.verbose,
        )
    except ValueError as e:
        p.error(str(e))
    try:
        server.serve()
    except KeyboardInterrupt:
        print("interrupted: the server goes down", flush=True)
        return 130
    return 0
