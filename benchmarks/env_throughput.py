"""Environment throughput: env-steps/s (and player-steps/s) of ``env.step`` with scripted NPCs and
random legal actions from ``env.action_space(params).sample``, in a jitted ``lax.scan``, for
several scenarios and batch sizes; one device (``jit``) and the library's default device split
(``shard_map`` over all local devices); compile time apart. Also a plain Python loop stepping one
env (jitted step, host loop) for the speed-up ratio. Results: benchmarks/results/env.json.

    python -m benchmarks.env_throughput [--quick] [--scenarios 1v1,2v2] [--batches 1,1024,8192]
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp

import jaxsoccer  # noqa: F401  (splits the CPU into one device per core)
from benchmarks.common import machine_info, rate, time_compiled, write_json
from jaxsoccer.util.parallel import batch_mesh, shard_batched


def make_rollout(env, params, B, T):
    """A function of (keys (B, 2)) that resets B envs and runs T random-action steps."""
    space = env.action_space(params)
    masked = env.action_spec.mode == "high_level"

    def one_env(key):
        k0, key = jax.random.split(key)
        obs, state = env.reset(k0, params)

        def body(c, _):
            state, key, acc = c
            key, ka, ks = jax.random.split(key, 3)
            a = space.sample(ka, mask=env.action_mask(state)) if masked else space.sample(ka)
            obs, state, r, term, trunc, info = env.step(ks, state, a, params)
            return (state, key, acc + jnp.sum(r) + jnp.sum(obs[..., :1])), None

        (state, _, acc), _ = jax.lax.scan(body, (state, key, jnp.float32(0.0)), None, length=T)
        return acc

    return lambda keys: jax.vmap(one_env)(keys)


def python_loop(env, params, steps):
    """Steps/s of a host loop over one env (jitted step; the way a plain Python agent drives it)."""
    step = jax.jit(env.step)
    space = env.action_space(params)
    sample = jax.jit(lambda k, s: space.sample(k, mask=env.action_mask(s)) if env.action_spec.mode == "high_level" else space.sample(k))
    key = jax.random.PRNGKey(0)
    obs, state = jax.jit(env.reset)(key, params)
    a = sample(key, state)
    jax.block_until_ready(step(key, state, a, params))
    t0 = time.perf_counter()
    for _i in range(steps):
        key, ka, ks = jax.random.split(key, 3)
        a = sample(ka, state)
        obs, state, r, term, trunc, info = step(ks, state, a, params)
    jax.block_until_ready(obs)
    return steps / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--scenarios", default="1v0,1v1,2v2,4v5")
    ap.add_argument("--batches", default=None)
    ap.add_argument("--obs", default="high_level")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--out", default=None, help="result file name under benchmarks/results (default env.json, env_quick.json with --quick)")
    a = ap.parse_args(argv)
    scen = a.scenarios.split(",")
    batches = [int(b) for b in a.batches.split(",")] if a.batches else ([1024] if a.quick else [1, 64, 1024, 8192, 16384])
    ndev = jax.device_count()
    rows = []
    for name in scen:
        env, params = jaxsoccer.make(name, obs=a.obs)
        P = env.layout.num_players
        for B in batches:
            T = 100 if a.quick else a.steps
            T = max(10, min(T, (600_000 // P) // max(B, 1)))  # a timed run of 1-5 s here (cost grows with players)
            keys = jax.random.split(jax.random.PRNGKey(0), B)
            roll = make_rollout(env, params, B, T)
            modes = [("1 device", jax.jit(roll))]
            if ndev > 1 and B % ndev == 0:
                modes.append((f"{ndev} devices", shard_batched(roll, batch_mesh()).sharded))
                if a.quick:  # the library's default device configuration only
                    modes = modes[1:]
            for mode, fn in modes:
                t = time_compiled(fn, keys)
                r = rate(B * T, t)
                rows.append(
                    dict(
                        scenario=name,
                        obs=a.obs,
                        players=P,
                        batch=B,
                        steps=T,
                        devices=mode,
                        env_steps_per_s=r,
                        player_steps_per_s=r["median"] * P,
                        compile_s=t["compile_s"],
                        run_s=t["median_s"],
                    )
                )
                print(
                    f"{name:5s} B={B:6d} T={T:5d} [{mode}]  {r['median']:12,.0f} env-steps/s (min {r['min']:,.0f}, max {r['max']:,.0f}; compile {t['compile_s']:.1f} s)",
                    flush=True,
                )
        loop = python_loop(env, params, 200 if a.quick else 1000)
        rows.append(dict(scenario=name, obs=a.obs, players=P, batch=1, devices="python loop", env_steps_per_s={"median": loop}))
        print(f"{name:5s} python loop over one env: {loop:,.0f} env-steps/s", flush=True)
    out = write_json(a.out or ("env.json" if not a.quick else "env_quick.json"), {"benchmark": "env_throughput", "machine": machine_info(), "results": rows})
    print("wrote", out)
    return rows


if __name__ == "__main__":
    main()
