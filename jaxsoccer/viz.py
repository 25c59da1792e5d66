"""Record episodes as a GIF or MP4.

    python -m jaxsoccer.viz --run runs/dqn_1v0 --out episode.gif         # greedy trained policy
    python -m jaxsoccer.viz --scenario 2v2 --policy npc --out npc.gif   # scripted players only
    python -m jaxsoccer.viz --scenario 1v1 --policy random --out r.gif  # uniformly random actions
    python -m jaxsoccer.viz --replay log/trial_*.npz --out trials.gif   # hfo_server --record files

``--run DIR`` loads a folder written by ``python -m jaxsoccer.train`` (``policy.msgpack``,
``policy.json``, ``config.yaml``), rebuilds its env and network and plays the greedy policy of
grid point ``--point`` and seed ``--policy-seed`` (both 0 by default) with the same frame stacking
as training. Without a run, ``--scenario NAME`` with ``--policy npc`` hands every controlled
player to the scripted team of its side (agent2d by default: an all-NPC game), ``--policy random``
samples the action space. ``--episodes`` episodes are recorded back to back (each episode is a
fresh game, ``env.reset``), the terminal frame of each held for ``--hold`` seconds; the status bar
shows the trial, cycle, HFO status and the goals so far. ``--replay FILE ...`` draws trials
recorded by ``python -m jaxsoccer.hfo_server --record`` instead (one episode per file, in the
order given). The file is written atomically.

From Python: :func:`record` returns the frames (and :func:`record_states` the raw states).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import List, Optional

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import registry
from jaxsoccer.algos.config import parse_scalar
from jaxsoccer.game import spaces as js
from jaxsoccer.game.state import GOAL, IN_GAME, STATUS_STRINGS
from jaxsoccer.hfo.replay import load_replay
from jaxsoccer.policies import load_policy
from jaxsoccer.render import render_episode, render_state
from jaxsoccer.util import compile_cache
from jaxsoccer.util.imports import import_modules

POLICIES = ("npc", "random")


def _npc_overrides(env) -> dict:
    """``make`` overrides that turn every controlled player of ``env`` into a scripted one."""
    c = env.cfg
    return {
        "offense_agents": 0,
        "offense_npcs": c.offense_agents + c.offense_npcs,
        "defense_agents": 0,
        "defense_npcs": c.defense_agents + c.defense_npcs,
        "agent_play_goalie": False,
    }


def scenario_policy(scenario: str, policy: str, **overrides):
    """``(env, params, act)`` for a scenario without a trained run; ``act(key, obs, state) -> action``."""

    if policy not in POLICIES:
        raise ValueError(f"--policy {policy!r} unknown; allowed: {', '.join(POLICIES)}")
    env, params = registry.make(scenario, **overrides)
    if policy == "npc":
        env, params = registry.make(scenario, **{**overrides, **_npc_overrides(env)})
        space = env.action_space(params)

        def act(key, obs, state):
            return jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), _zeros_action(space))
    else:
        space = env.action_space(params)

        def act(key, obs, state):
            return space.sample(key)

    return env, params, act


def _zeros_action(space):
    if isinstance(space, js.Tuple):
        return tuple(_zeros_action(s) for s in space.spaces)
    return jax.ShapeDtypeStruct(space.shape, space.dtype)


def run_policy(run_dir: str, point: int = 0, seed: int = 0):
    """``(env, params, act, init_carry, push, trainer)`` for the greedy policy of a training run
    folder (:func:`jaxsoccer.load_policy`). The policy reads a carry, the frame stack:
    ``init_carry(obs)`` starts it, ``act(key, obs, state, carry) -> action`` and ``push(carry, obs)
    -> carry`` after each step."""
    pol = load_policy(run_dir, point, seed)
    return pol.env, pol.params, pol.step, pol.init_carry, pol.push, pol.trainer


def record_states(env, params, act, key, episodes: int = 1, max_steps: int = 1000, init_carry=None, push=None):
    """Play ``episodes`` episodes (each a fresh ``env.reset``) and return, per episode, the list of
    ``(state, status)`` of every cycle (host copies), the last one the terminal state before any
    reset. ``act(key, obs, state[, carry])`` gives the action; ``init_carry`` / ``push`` maintain a
    carry (a frame stack) when given."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if max_steps < 1:
        raise ValueError(f"max_steps must be >= 1, got {max_steps}")
    stateful = init_carry is not None

    def one(key, obs, state, carry):
        k_act, k_env = jax.random.split(key)
        a = act(k_act, obs, state, carry) if stateful else act(k_act, obs, state)
        obs, state, r, term, trunc, info = env.step_env(k_env, state, a, params)
        if stateful:
            carry = push(carry, obs)
        return obs, state, term | trunc, info["status"], carry

    step = jax.jit(one)
    reset = jax.jit(env.reset)
    out = []
    for _ep in range(episodes):
        key, k0 = jax.random.split(key)
        obs, state = reset(k0, params)
        carry = init_carry(obs) if stateful else jnp.zeros(())
        frames = [(jax.device_get(state), 0)]
        for _ in range(max_steps):
            key, k = jax.random.split(key)
            obs, state, done, status, carry = step(k, obs, state, carry)
            frames.append((jax.device_get(state), int(status)))
            if bool(done):
                break
        out.append(frames)
    return out


def frames_from_states(episodes_states, layout, hold_frames: int = 10, text: Optional[str] = None, scale: float = 1.0, trail: int = 8) -> List[np.ndarray]:
    """RGB frames of recorded episodes: status bar with the running score, a short ball trail, the
    terminal frame repeated ``hold_frames`` times."""

    frames, goals, done_eps = [], 0, 0
    for states in episodes_states:
        balls = []
        for _i, (st, status) in enumerate(states):
            balls.append(np.asarray(st.world.ball_pos))
            terminal = status != IN_GAME
            if terminal:
                done_eps += 1
                goals += int(status == GOAL)
            img = render_state(st, layout, status=status, text=text, score=(goals, done_eps), ball_trail=balls[-trail - 1 : -1] if trail else None, scale=scale)
            frames.append(img)
            if terminal:
                frames.extend([img] * hold_frames)
    return frames


MAX_FPS = 1000.0  # frames per second of a video
MAX_SCALE = 8.0  # frame size factor: 8x is about 4,000 x 3,000 pixels a frame
MAX_HOLD = 60.0  # seconds a terminal frame is held
MAX_FRAMES = 100_000  # cycles recorded into one video (each frame is held in memory before writing)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m jaxsoccer.viz", description=__doc__.split("\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a folder written by python -m jaxsoccer.train")
    src.add_argument("--scenario", help="a registered scenario (with --policy)")
    src.add_argument("--replay", nargs="+", metavar="FILE", help="trial files written by python -m jaxsoccer.hfo_server --record")
    ap.add_argument("--policy", default="npc", help=f"without --run: {' or '.join(POLICIES)} (default npc)")
    ap.add_argument("--out", required=True, help="output file: .gif (no ffmpeg needed) or .mp4 (imageio-ffmpeg)")
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--max-steps", type=int, default=500, help="cap on the cycles of one episode")
    ap.add_argument("--seed", type=int, default=0, help="rollout seed")
    ap.add_argument("--point", type=int, default=0, help="--run: sweep grid point")
    ap.add_argument("--policy-seed", type=int, default=0, help="--run: which training seed's policy")
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--hold", type=float, default=1.0, help="seconds to hold each terminal frame")
    ap.add_argument("--scale", type=float, default=1.0, help="frame size factor")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="--scenario: jaxsoccer.make override (repeatable), e.g. --set frames_per_trial=200"
    )
    ap.add_argument("--import", dest="imports", action="append", default=[], metavar="MODULE", help="import a module first (registers your scenarios / hooks)")
    args = ap.parse_args(argv)
    compile_cache.enable()  # JAX's persistent compilation cache (JAXSOCCER_COMPILATION_CACHE=0: off)
    try:
        import_modules(args.imports)
        if os.path.splitext(args.out)[1].lower() not in (".gif", ".mp4"):
            raise ValueError(f"--out {args.out}: use a .gif or .mp4 file name")
        if os.path.isdir(args.out):
            raise ValueError(f"--out {args.out!r} is a folder; name the .gif or .mp4 file to write")
        for flag, v, lo, hi in (("--fps", args.fps, 0.0, MAX_FPS), ("--scale", args.scale, 0.0, MAX_SCALE), ("--hold", args.hold, -1e-12, MAX_HOLD)):
            if not (math.isfinite(v) and lo < v <= hi):
                raise ValueError(f"{flag} = {v!r} is out of range; allowed: {max(lo, 0.0):g} {'<' if lo >= 0 else '<='} {flag} <= {hi:g}")
        for flag, v, lo in (("--episodes", args.episodes, 1), ("--max-steps", args.max_steps, 1)):
            if v < lo:
                raise ValueError(f"{flag} = {v} must be >= {lo}")
        if args.episodes * args.max_steps > MAX_FRAMES:
            raise ValueError(f"--episodes x --max-steps = {args.episodes * args.max_steps:,} cycles exceeds the {MAX_FRAMES:,} frames one video can hold here")
        key = jax.random.PRNGKey(args.seed)
        if args.replay:
            eps, env = [], None
            for path in args.replay:
                env_i, states = load_replay(path)
                if env is not None and env_i.layout != env.layout:
                    raise ValueError(f"--replay {path}: a {env_i.cfg.name} game; the files before it are {env.cfg.name}: draw each game's trials apart")
                env = env_i
                eps.append(states)
            if sum(len(e) for e in eps) > MAX_FRAMES:
                raise ValueError(f"--replay: {sum(len(e) for e in eps):,} cycles exceed the {MAX_FRAMES:,} frames one video can hold here; pass fewer files")
            label = f"{env.cfg.name} replay"
        elif args.run:
            if args.set:
                raise ValueError("--set applies to --scenario only (a run records its own env)")
            env, params, act, init_carry, push, trainer = run_policy(args.run, args.point, args.policy_seed)
            label = f"{trainer.cfg.algo.name} {trainer.cfg.env.scenario}"
            eps = record_states(env, params, act, key, args.episodes, args.max_steps, init_carry, push)
        else:
            over = {}
            for s in args.set:
                if "=" not in s:
                    raise ValueError(f"--set {s!r}: expected key=value")
                k, v = s.split("=", 1)
                over[k.strip()] = parse_scalar(v)
            env, params, act = scenario_policy(args.scenario, args.policy, **over)
            label = f"{args.scenario} {args.policy}"
            eps = record_states(env, params, act, key, args.episodes, args.max_steps)
        frames = frames_from_states(eps, env.layout, hold_frames=int(round(args.hold * args.fps)), text=label, scale=args.scale)
        render_episode(frames, args.out, fps=args.fps)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    n = sum(len(e) for e in eps)
    statuses = [e[-1][1] for e in eps]

    print(f"wrote {args.out}: {len(eps)} episode(s), {n} cycles, {len(frames)} frames; ends: {', '.join(STATUS_STRINGS[s] for s in statuses)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
