"""Stable-Baselines3 DQN on the gymnasium adapter ``jaxsoccer/HFO-1v0-v0`` (needs the ``sb3`` extra).

    pip install 'jaxsoccer[sb3]'          # stable-baselines3 + torch
    python examples/sb3_train.py --timesteps 50000 --eval-episodes 50

Off-the-shelf SB3 code, unchanged: ``gymnasium.make`` gives a NumPy env with a ``Box`` float32
observation (HFO's high-level features) and a ``Discrete`` action (the ``hfo_offense`` table:
Move, Shoot, Dribble, Go_To_Ball, Intercept, Reorient, No-op), and HFO's frames-per-trial limit
ends episodes (``truncated``). The greedy policy is then evaluated on fresh episodes, counting
``info["status"] == GOAL``. SB3 ignores the env's legal-action mask (``info["action_mask"]``);
an illegal choice (e.g. Shoot without the ball) simply does nothing that cycle, as in HFO.

Without stable_baselines3 installed the script prints how to install it and exits with status 1.
"""

from __future__ import annotations

import argparse
import sys
from typing import Dict, List, Optional


def main(argv: Optional[List[str]] = None) -> Optional[Dict[str, float]]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env-id", default="jaxsoccer/HFO-1v0-v0")
    ap.add_argument("--timesteps", type=int, default=50_000, help="SB3 training steps")
    ap.add_argument("--learning-starts", type=int, default=1000)
    ap.add_argument("--frames-per-trial", type=int, default=500, help="HFO's trial time limit (cycles)")
    ap.add_argument("--eval-episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--save", default=None, help="save the SB3 model here (.zip)")
    args = ap.parse_args(argv)
    try:
        from stable_baselines3 import DQN
    except ImportError:
        print(
            "examples/sb3_train.py needs Stable-Baselines3, which is not installed: pip install 'jaxsoccer[sb3]'  (or: pip install stable-baselines3)",
            file=sys.stderr,
        )
        return None

    import gymnasium as gym

    import jaxsoccer  # noqa: F401  (registers the jaxsoccer/HFO-* ids)
    from jaxsoccer.game.state import GOAL

    env = gym.make(args.env_id, frames_per_trial=args.frames_per_trial)
    model = DQN(
        "MlpPolicy",
        env,
        learning_rate=1e-3,
        buffer_size=50_000,
        learning_starts=args.learning_starts,
        batch_size=64,
        gamma=0.99,
        train_freq=4,
        target_update_interval=1000,
        exploration_fraction=0.3,
        exploration_final_eps=0.05,
        seed=args.seed,
        verbose=0,
    )
    model.learn(total_timesteps=args.timesteps)
    if args.save:
        model.save(args.save)
    goals, lengths = 0, []
    for ep in range(args.eval_episodes):
        obs, info = env.reset(seed=args.seed + 10_000 + ep)
        done, n = False, 0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(int(action))
            done, n = terminated or truncated, n + 1
        goals += int(info["status"] == GOAL)
        lengths.append(n)
    rate = goals / max(args.eval_episodes, 1)
    print(
        f"SB3 DQN on {args.env_id}, {args.timesteps} steps: greedy goal rate {rate:.3f} "
        f"({goals}/{args.eval_episodes} episodes, mean length {sum(lengths) / max(len(lengths), 1):.0f} cycles)"
    )
    return {"goal_rate": rate, "episodes": args.eval_episodes}


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
