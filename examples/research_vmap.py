"""The environment in research code: a batch of games under ``jax.vmap``, a hand-written policy,
and a jitted ``lax.scan`` rollout; prints its goal rate against a random policy.

    python examples/research_vmap.py                         # 1v1 against the goalie, 256 games
    python examples/research_vmap.py --scenario 1v0 --games 64 --steps 300

The policy reads the high-level observation: feature 5 is HFO's "able to kick" flag (+1 / -1) and
feature 6 the distance to the goal centre, normalised to [-1, 1] over [0, 85.9] m. With the ball it
plays SHOOT within ``--shoot-range`` metres of the goal and DRIBBLE (towards the goal) farther out;
without the ball, GO_TO_BALL. The random policy draws a legal
action uniformly (the env's action mask, seed 004's). Both run through the same compiled function:
``eps`` (traced) is the probability of the random action, 0 for the hand-written policy and 1 for
the random one. ``env.step`` resets a finished trial in the same step, so one scan of ``--steps``
cycles plays several episodes per game; the goal rate is goals / episodes that ended.
"""

from __future__ import annotations

import argparse
import functools
import time
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp

import jaxsoccer
from jaxsoccer.game.state import GOAL
from jaxsoccer.util.xla import compiler_options

KICKABLE, GOAL_DIST = 5, 6  # high-level features: +1 when kickable; goal-centre distance Dn
MAX_DIST = 85.90838  # Dn(d) = 2 d / MAX_DIST - 1 (jaxsoccer.game.features)


def make_rollout(env, params, games: int, steps: int, shoot_range: float = 12.0):
    """``run(key, eps) -> (episodes, goals, lengths)`` summed over ``games`` games of ``steps`` cycles."""
    names = list(env.action_names)
    go, shoot, dribble = names.index("Go_To_Ball"), names.index("Shoot"), names.index("Dribble")
    near = 2.0 * shoot_range / MAX_DIST - 1.0

    def policy(key, obs, mask, eps):
        k_rand, k_mix = jax.random.split(key)
        with_ball = jnp.where(obs[:, GOAL_DIST] < near, shoot, dribble)
        hand = jnp.where(obs[:, KICKABLE] > 0, with_ball, go)  # (A,)
        rand = jax.random.categorical(k_rand, jnp.where(mask, 0.0, -jnp.inf))  # uniform over legal actions
        return jnp.where(jax.random.uniform(k_mix, hand.shape) < eps, rand, hand).astype(jnp.int32)

    def one_game(key, eps):
        k_reset, k_run = jax.random.split(key)
        obs, state = env.reset(k_reset, params)

        def body(carry, key):
            obs, state, mask = carry
            k_act, k_step = jax.random.split(key)
            action = policy(k_act, obs, mask, eps)
            obs, state, reward, terminated, truncated, info = env.step(k_step, state, action, params)
            done = terminated | truncated
            return (obs, state, info["action_mask"]), (done, info["status"] == GOAL, jnp.where(done, info["episode_stats"]["length"], 0))

        _, (done, goal, length) = jax.lax.scan(body, (obs, state, env.action_mask(state)), jax.random.split(k_run, steps))
        return done.sum(), goal.sum(), length.sum()

    @functools.partial(jax.jit, compiler_options=compiler_options())  # JAXSOCCER_XLA_OPT_LEVEL, if set
    def run(key, eps):
        episodes, goals, lengths = jax.vmap(one_game, (0, None))(jax.random.split(key, games), eps)
        return episodes.sum(), goals.sum(), lengths.sum()

    return run


def main(argv: Optional[List[str]] = None) -> Dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="1v1")
    ap.add_argument("--action-set", default="seed004", help="a discrete table with Go_To_Ball, Shoot and Dribble")
    ap.add_argument("--shoot-range", type=float, default=12.0, help="shoot within this distance of the goal (m)")
    ap.add_argument("--games", type=int, default=256, help="games played in parallel (vmap)")
    ap.add_argument("--steps", type=int, default=1000, help="cycles per game (scan length)")
    ap.add_argument("--frames-per-trial", type=int, default=500, help="HFO's trial time limit")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env, params = jaxsoccer.make(args.scenario, action_set=args.action_set, frames_per_trial=args.frames_per_trial)
    run = make_rollout(env, params, args.games, args.steps, args.shoot_range)
    key = jax.random.PRNGKey(args.seed)
    t = time.time()
    jax.block_until_ready(run(key, 0.0))  # compile once; eps is traced, so both policies share it
    print(f"{env}: {args.games} games x {args.steps} cycles, compiled in {time.time() - t:.1f} s")
    out = {}
    for name, eps in (("hand-written", 0.0), ("random", 1.0)):
        t = time.time()
        episodes, goals, lengths = (int(x) for x in jax.block_until_ready(run(key, eps)))
        dt = time.time() - t
        rate = goals / episodes if episodes else 0.0
        mean_len = lengths / episodes if episodes else float("nan")
        print(
            f"{name:>12}: goal rate {rate:.3f} ({goals}/{episodes} episodes, mean length {mean_len:.0f} cycles; "
            f"{args.games * args.steps / dt:,.0f} env steps/s)"
        )
        out[name] = rate
        out[f"{name}_episodes"] = episodes
    return out


if __name__ == "__main__":
    main()
