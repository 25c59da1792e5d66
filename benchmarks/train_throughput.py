"""End-to-end training throughput: env steps/s and gradient updates/s of the compiled training
loop (environment steps, replay, updates, target updates in one program), for DQN, Dueling Double
DQN, DDPG (``configs/dqn_1v0.yaml``'s loop: its envs and updates per step) and PQN
(``configs/pqn_1v0.yaml``: rollouts of 2048 envs) on 1v0 at 1 and 8 seeds (and the seeds-scaling
curve of DQN), compile time apart.

    python -m benchmarks.train_throughput [--quick]

Results: benchmarks/results/train.json.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import jax

import jaxsoccer  # noqa: F401
from benchmarks.common import machine_info, write_json
from jaxsoccer.algos.config import load_config
from jaxsoccer.algos.loop import make_train

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

VARIANTS = {
    "dqn": ["algo.name=dqn"],
    "dueling_ddqn": ["algo.name=dqn", "algo.double=true", "algo.dueling=true", "algo.network.dueling_hidden=[64]"],
    "ddpg": ["algo.name=ddpg", "env.overrides.actions=move_kick", "algo.actor.hidden=[128,64]", "algo.critic.hidden=[128,64]"],
    "pqn": [],
}
CONFIG_OF = {"pqn": "pqn_1v0.yaml"}  # the others: dqn_1v0.yaml


def measure(variant, seeds, chunk_steps, reps):
    sets = list(VARIANTS[variant]) + [
        f"train.seeds={seeds}",
        f"train.chunk_env_steps={chunk_steps}",
        f"train.total_env_steps={chunk_steps * (reps + 2)}",
        "algo.learning_starts=0",
    ]
    cfg = load_config(os.path.join(ROOT, "configs", CONFIG_OF.get(variant, "dqn_1v0.yaml")), sets)
    trainer = make_train(cfg)
    S = seeds
    keys = jax.random.split(jax.random.PRNGKey(0), S)[None]  # (grid point, seed, 2)
    _, hp = trainer.grid()
    init = trainer.batched("init")
    chunk = trainer.batched("chunk")
    env_params = trainer.env_params
    t0 = time.perf_counter()
    runner = jax.block_until_ready(init(keys, hp, env_params))
    runner, m = chunk(runner, hp, env_params)  # compile + first chunk
    jax.block_until_ready(m)
    first = time.perf_counter() - t0
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        runner, m = chunk(runner, hp, env_params)
        jax.block_until_ready(m)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    env_steps = trainer.chunk_env_steps * S
    per_iter = trainer.learner.updates_per_iteration if trainer.on_policy else cfg.algo.gradient_steps
    updates = trainer.iters_per_chunk * per_iter * S  # learning_starts = 0: every iteration updates
    row = dict(
        variant=variant,
        seeds=S,
        num_envs=cfg.train.num_envs,
        chunk_env_steps_per_seed=trainer.chunk_env_steps,
        compile_plus_first_chunk_s=round(first, 2),
        chunk_s_median=med,
        chunk_s_min=min(times),
        chunk_s_max=max(times),
        env_steps_per_s=env_steps / med,
        updates_per_s=(updates / med) if updates else None,
    )
    print(
        f"{variant:13s} seeds={S}  {row['env_steps_per_s']:10,.0f} env-steps/s"
        + (f"  {row['updates_per_s']:8,.0f} updates/s" if updates else "")
        + f"  (chunk {med:.2f} s; compile+first {first:.1f} s)",
        flush=True,
    )
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    rows = []
    if a.quick:
        rows.append(measure("dqn", 1, 8192, 3))
        rows.append(measure("pqn", 1, 65536, 3))
    else:
        for v in VARIANTS:
            for s in (1, 8):
                rows.append(measure(v, s, 32768, 3))
        for s in (2, 4):
            rows.append(measure("dqn", s, 32768, 3))
    path = write_json("train_quick.json" if a.quick else "train.json", {"benchmark": "train_throughput", "machine": machine_info(), "results": rows})
    print("wrote", path)
    return rows


if __name__ == "__main__":
    main()
