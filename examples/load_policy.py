"""Load a trained policy from its run folder and use it from Python.

    python -m jaxsoccer.train --config configs/dqn_1v0.yaml --out runs/dqn_1v0
    python examples/load_policy.py --run runs/dqn_1v0 --games 256

``jaxsoccer.load_policy`` rebuilds the run's env and network; ``pol.act(obs, key)`` is the greedy
action for one game's observation (jittable, vmappable), and the policy object itself goes to
``jaxsoccer.rollout`` (which keeps a frame stack when the run used one).
"""

from __future__ import annotations

import argparse
from typing import Dict, List, Optional

import jax

import jaxsoccer


def main(argv: Optional[List[str]] = None) -> Dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", required=True, help="a folder written by python -m jaxsoccer.train")
    ap.add_argument("--games", type=int, default=256)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    pol = jaxsoccer.load_policy(args.run)
    key = jax.random.PRNGKey(args.seed)
    obs, state = pol.env.reset(key, pol.params)
    out = {}
    if pol.frame_stack == 1:
        action = jax.jit(pol.act)(obs, key)
        print(f"first observation {tuple(obs.shape)} -> greedy action {jax.tree.map(lambda a: a.tolist(), action)}")
        out["first_action"] = action
    eps = jaxsoccer.rollout(pol.env, pol.params, pol, key, num_envs=args.games, num_steps=args.steps)
    s = jaxsoccer.episodes.summary(eps)
    lo, hi = s["goal_rate_ci95"]
    print(f"{pol.config.algo.name} on {pol.config.env.scenario}: {s['episodes']} episodes, goal rate {s['goal_rate']:.1%} (95% CI {lo:.1%}-{hi:.1%})")
    out.update(goal_rate=s["goal_rate"], episodes=s["episodes"])
    return out


if __name__ == "__main__":
    main()
