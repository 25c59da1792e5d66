"""Golden digests: fixed-key rollouts of every named scenario and action mode, and one short
training run per learner, reduced to SHA-256 digests of every array they produce.

A refactor that claims to be bit-identical must leave every digest unchanged. Bits depend on the
platform (jax / jaxlib version, CPU model), so ``tests/data/golden.json`` keeps one table per
platform fingerprint; on a platform with no table the check says so and records nothing.

    python tests/golden.py --record            # add / replace this platform's table
    python tests/golden.py --check [--cases A,B] # compare (exit 1 on a mismatch)

Runs in its own process (the test calls it that way), so that XLA flags and device counts set by
other tests cannot change the bits.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import sys

os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ["JAXSOCCER_CPU_DEVICES"] = "1"  # one device: the digests must not depend on the core count
os.environ["JAXSOCCER_XLA_OPT_LEVEL"] = "1"  # faster compiles; fixed, so the bits are comparable

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)  # run as a script from tests/: the repository's benchmarks package

from benchmarks.common import machine_info  # noqa: E402

GOLDEN = os.path.join(HERE, "data", "golden.json")
STEPS = 48
# info keys added after the digests were recorded: left out of the digest (their own tests check
# them), so that everything the env returned before is still compared bit for bit
ADDED_INFO_KEYS = ("invalid_actions", "frame_limit", "untouched_limit", "defense_decisions")
# training metrics added after the digests were recorded, left out likewise
ADDED_METRICS = ("out_of_time_untouched", "out_of_time_frame_limit")
BATCH = 3

# (case name, scenario, make() overrides): every named scenario with its defaults, every action
# mode, every observation mode, and the scripted styles
ROLLOUTS = [
    ("1v0", "1v0", {}),
    ("1v1", "1v1", {}),
    ("1v2", "1v2", {}),
    ("2v1", "2v1", {}),
    ("2v2", "2v2", {}),
    ("3v3", "3v3", {}),
    ("4v5", "4v5", {}),
    ("defense_1v2", "defense_1v2", {}),
    ("defense_2v2", "defense_2v2", {}),
    ("empty_goal", "empty_goal", {}),
    ("against_keeper", "against_keeper", {}),
    ("2v2/mid_level", "2v2", {"actions": "mid_level"}),
    ("2v2/low_level", "2v2", {"actions": "low_level", "obs": "low_level"}),
    ("1v1/dash", "1v1", {"actions": "dash"}),
    ("1v1/move_kick", "1v1", {"actions": "move_kick"}),
    ("2v2/any", "2v2", {"actions": "any"}),
    ("defense_2v2/any", "defense_2v2", {"actions": "any"}),
    ("2v2/seed004_masked", "2v2", {"action_set": "seed004", "action_mask": True}),
    ("defense_1v2/seed001", "defense_1v2", {"action_set": "seed001_defense", "obs_subset": "seed001_defense", "reward": "seed001_defense"}),
    ("1v0/pixels_repeat", "1v0", {"obs": "pixels", "action_repeat": 2, "reward": "seed002"}),
    ("2v2/handcoded_threefry", "2v2", {"offense_team": "handcoded", "defense_team": "handcoded", "rng": "threefry"}),
    ("2v2/deterministic", "2v2", {"deterministic": True, "offense_team": "random", "defense_team": "agent2d"}),
]

# (case name, config file, --set overrides): one short run per learner form
TRAININGS = [
    ("dqn", "configs/smoke.yaml", ["train.total_env_steps=1024", "train.chunk_env_steps=512", "algo.learning_starts=256"]),
    (
        "dueling_ddqn",
        "configs/smoke.yaml",
        ["train.total_env_steps=1024", "train.chunk_env_steps=512", "algo.learning_starts=256", "algo.double=true", "algo.dueling=true"],
    ),
    (
        "ddpg_discrete",
        "configs/defense_ddpg.yaml",
        ["train.total_env_steps=512", "train.chunk_env_steps=256", "train.num_envs=8", "train.seeds=1", "algo.learning_starts=128"],
    ),
    (
        "pddpg",
        "configs/pddpg_1v0.yaml",
        ["train.total_env_steps=512", "train.chunk_env_steps=256", "train.num_envs=8", "train.seeds=1", "algo.learning_starts=128"],
    ),
    (
        "probe_ddpg_continuous",
        "configs/smoke_probe.yaml",
        [
            "env.scenario=probe/continuous",
            "env.overrides={}",
            "algo.name=ddpg",
            "algo.form=continuous",
            "train.total_env_steps=512",
            "train.chunk_env_steps=256",
        ],
    ),
]


def fingerprint() -> str:
    """jax / jaxlib versions and the CPU model: what the bits of an XLA CPU program depend on."""
    import jaxlib

    return f"jax {jax.__version__} / jaxlib {jaxlib.__version__} / {platform.machine()} / {machine_info()['cpu'] or 'unknown CPU'}"


def digest(tree) -> str:
    """SHA-256 over the dtype, shape and bytes of every leaf, in tree order."""
    h = hashlib.sha256()
    leaves, treedef = jax.tree_util.tree_flatten(jax.device_get(tree))
    h.update(str(treedef).encode())
    for x in leaves:
        a = np.asarray(x)
        if a.dtype == object or jax.dtypes.issubdtype(a.dtype, jax.dtypes.prng_key):
            a = np.asarray(jax.random.key_data(x))
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def rollout_digest(scenario: str, overrides: dict) -> str:
    import jaxsoccer

    env, params = jaxsoccer.make(scenario, **overrides)
    space = env.action_space(params)

    def one(key):
        k0, k1 = jax.random.split(key)
        obs, state = env.reset(k0, params)

        def body(carry, k):
            state = carry
            ka, ks = jax.random.split(k)
            action = space.sample(ka)
            out = env.step(ks, state, action, params)
            info = {k: v for k, v in out[5].items() if k not in ADDED_INFO_KEYS}
            return out[1], (action, out[0], out[2], out[3], out[4], info)

        state, trace = jax.lax.scan(body, state, jax.random.split(k1, STEPS))
        return obs, state, trace

    keys = jax.random.split(jax.random.PRNGKey(2026), BATCH)
    run = jax.jit(jax.vmap(one), compiler_options={"xla_backend_optimization_level": 1})
    return digest(run(keys))


def training_digest(config: str, sets) -> str:
    from jaxsoccer.algos import config as C
    from jaxsoccer.train import make_train

    cfg = C.load_config(os.path.join(ROOT, config), list(sets))
    tr = make_train(cfg)
    _, hp = tr.grid()
    seeds = cfg.train.seeds
    keys = jnp.stack([jax.random.PRNGKey(s) for s in range(seeds)])[None]
    keys = jnp.broadcast_to(keys, (hp_points(hp),) + keys.shape[1:])
    runner = tr.batched("init")(keys, hp, tr.env_params)
    metrics = []
    n = cfg.train.total_env_steps // tr.chunk_env_steps
    for _ in range(n):
        runner, m = tr.batched("chunk")(runner, hp, tr.env_params)
        metrics.append({k: v for k, v in m.items() if k not in ADDED_METRICS})
    return digest((tr.batched("policy")(runner), metrics))


def hp_points(hp) -> int:
    leaves = jax.tree_util.tree_leaves(hp)
    return int(np.shape(leaves[0])[0]) if leaves else 1


def compute(names=None) -> dict:
    out = {}
    for name, scenario, over in ROLLOUTS:
        if names is None or name in names:
            out["rollout/" + name] = rollout_digest(scenario, over)
            print(f"rollout/{name}: {out['rollout/' + name][:16]}", flush=True)
    for name, config, sets in TRAININGS:
        if names is None or name in names:
            out["train/" + name] = training_digest(config, sets)
            print(f"train/{name}: {out['train/' + name][:16]}", flush=True)
    return out


def _load():
    if not os.path.exists(GOLDEN):
        return {}
    with open(GOLDEN) as f:
        return json.load(f)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    ap.add_argument("--record", action="store_true", help="write this platform's digests to tests/data/golden.json")
    ap.add_argument("--check", action="store_true", help="compare with the recorded digests (the default)")
    ap.add_argument("--cases", default=None, help="comma list of case names (default: all)")
    args = ap.parse_args(argv)
    names = set(args.cases.split(",")) if args.cases else None
    known = {n for n, _, _ in ROLLOUTS} | {n for n, _, _ in TRAININGS}
    if names and names - known:
        ap.error(f"unknown case(s) {sorted(names - known)}; known: {sorted(known)}")
    fp = fingerprint()
    table = _load()
    if not args.record and fp not in table:
        print(f"NO-REFERENCE: no golden digests recorded for platform {fp!r}; recorded: {sorted(table)}")
        return 3
    got = compute(names)
    if args.record:
        table.setdefault(fp, {}).update(got)
        tmp = GOLDEN + ".tmp"
        with open(tmp, "w") as f:
            json.dump(table, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(tmp, GOLDEN)
        print(f"recorded {len(got)} digests for {fp}")
        return 0
    ref = table[fp]
    bad = [k for k, v in got.items() if ref.get(k) != v]
    for k in bad:
        print(f"MISMATCH {k}: got {got[k][:16]}, recorded {str(ref.get(k))[:16]}")
    print(f"{len(got) - len(bad)} of {len(got)} digests match")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
