"""A custom reward, a custom spawn and batched rollouts with per-episode statistics.

    python examples/research_hooks.py                      # 1v1 from the penalty spot, 256 games
    python examples/research_hooks.py --games 64 --steps 300

The spawn hook puts the ball within ``--spread`` metres of the penalty spot (41.5, 0) with the
attacker one metre behind it and the goalie on its line; the reward hook pays the ball's progress
towards the goal each cycle and 10 for a goal. ``jaxsoccer.rollout`` plays the games with a
hand-written policy (go to the ball, shoot when kickable) and with random legal actions, and
``jaxsoccer.episodes.summary`` reduces the episodes to rates with their 95 % intervals.
"""

from __future__ import annotations

import argparse
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp
import numpy as np

import jaxsoccer
from jaxsoccer.game.state import GOAL

PENALTY_SPOT = (41.5, 0.0)  # metres, server frame: the attacked goal is at x = 52.5
GOALIE_LINE = (51.5, 0.0)


def ball_progress(prev_state, state, status, params):
    """Reward hook: the ball's x progress this cycle (metres) for the one controlled attacker, 10 on a goal."""
    progress = state.world.ball_pos[0] - prev_state.world.ball_pos[0]
    return jnp.reshape(progress + 10.0 * (status == GOAL), (1,))


def penalty_spawn(spread: float):
    """Spawn hook: ball near the penalty spot, attacker behind it, goalie (and anyone else) on the goal line."""

    def spawn(key, params, layout):
        ball = jnp.asarray(PENALTY_SPOT) + jax.random.uniform(key, (2,), minval=-spread, maxval=spread)
        pos = jnp.tile(jnp.asarray(GOALIE_LINE), (layout.num_players, 1))
        pos = pos.at[0].set(ball - jnp.array([1.0, 0.0]))  # slot 0: the controlled attacker
        return {"ball_pos": ball, "pos": pos, "body": jnp.zeros((layout.num_players,))}

    return spawn


def main(argv: Optional[List[str]] = None) -> Dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--games", type=int, default=256, help="games played in parallel")
    ap.add_argument("--steps", type=int, default=500, help="steps per game")
    ap.add_argument("--spread", type=float, default=2.0, help="ball spawn half-width around the penalty spot (m)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env, params = jaxsoccer.make("1v1", reward=ball_progress, spawn=penalty_spawn(args.spread), frames_per_trial=100)
    shoot, go = env.action_names.index("Shoot"), env.action_names.index("Go_To_Ball")

    def hand_written(key, obs, state):
        return jnp.where(obs[:, 5] > 0, shoot, go).astype(jnp.int32)  # feature 5: +1 when kickable

    out = {}
    for name, policy in (("hand-written", hand_written), ("random legal", None)):
        eps = jaxsoccer.rollout(env, params, policy, jax.random.PRNGKey(args.seed), num_envs=args.games, num_steps=args.steps)
        s = jaxsoccer.episodes.summary(eps)
        lo, hi = s["goal_rate_ci95"]
        print(
            f"{name:>12}: {s['episodes']} episodes, goal rate {s['goal_rate']:.1%} (95% CI {lo:.1%}-{hi:.1%}), "
            f"mean length {s['mean_length']:.1f} cycles, mean return {np.mean(s['mean_return']):.2f}"
        )
        out[name] = s["goal_rate"]
        out[f"{name}_episodes"] = s["episodes"]
        out[f"{name}_return"] = float(np.mean(s["mean_return"]))
    return out


if __name__ == "__main__":
    main()
