"""Environment throughput: env-steps/s (and player-steps/s) of ``env.step`` with scripted NPCs, in a
jitted ``lax.scan``, for several scenarios and batch sizes; one device (``jit``) and the library's
default device split (``shard_map`` over all local devices); compile time apart. Two action
kinds: random legal actions (``env.action_space(params).sample`` with the action mask) and
uniformly random ones (no mask). Two regimes per row: ``env_steps_per_s`` from a fresh spawn
(the first chunk of 100 cycles: mostly trial openings) and ``steady_env_steps_per_s`` after a warm-up
(300 cycles per game, then 1000 timed cycles in chunks of 100; trials reset automatically). Also a
plain Python loop stepping one env (jitted step, host loop) for the speed-up ratio. Results:
benchmarks/results/env.json.

    python -m benchmarks.env_throughput [--quick] [--scenarios 1v1,2v2] [--batches 1,1024,8192] [--actions legal,uniform]
"""

from __future__ import annotations

import argparse
import time

import jax

import jaxsoccer  # noqa: F401  (splits the CPU into one device per core)
from benchmarks.common import machine_info, rate, time_compiled, write_json
from jaxsoccer.util.parallel import batch_mesh, shard_batched

ACTIONS = ("legal", "uniform")


def _policy(env, params, actions):
    """A function (key, state) -> action: random legal actions (``legal``: the action mask where the
    action space has one) or uniformly random ones over the whole space (``uniform``: what an
    unmasked epsilon-greedy learner sends, SHOOT / PASS / DRIBBLE without the ball included)."""
    if actions not in ACTIONS:
        raise ValueError(f"actions {actions!r}: allowed {', '.join(ACTIONS)}")
    space = env.action_space(params)
    masked = actions == "legal" and env.action_spec.mode == "high_level"
    return lambda key, state: space.sample(key, mask=env.action_mask(state)) if masked else space.sample(key)


def make_steady(env, params, T, actions="legal"):
    """(init, run) for steady-state rollouts: ``init(keys)`` resets the games, ``run(carry)``
    advances every game T cycles (trials reset automatically), so after a warm-up the cycles are
    weighted as in training (openings, mid-game and terminal cycles alike)."""
    policy = _policy(env, params, actions)

    def init(keys):
        return jax.vmap(lambda k: (env.reset(k, params)[1], k))(keys)

    def run(carry):
        def one(c, _):
            state, key = c
            key, ka, ks = jax.random.split(key, 3)
            _, state, _, _, _, _ = env.step(ks, state, policy(ka, state), params)
            return (state, key), None

        return jax.vmap(lambda c: jax.lax.scan(one, c, None, length=T)[0])(carry)

    return init, run


def steady_rate(init, run, keys, B, T, warmup_chunks, chunks):
    """env-steps/s of ``run`` after ``warmup_chunks`` calls (the first one compiles), over
    ``chunks`` timed calls: dict(median, min, max, cycles_per_game)."""
    carry = jax.block_until_ready(init(keys))
    for _ in range(max(1, warmup_chunks)):
        carry = jax.block_until_ready(run(carry))
    times = []
    for _ in range(chunks):
        t0 = time.perf_counter()
        carry = jax.block_until_ready(run(carry))
        times.append(time.perf_counter() - t0)
    times.sort()
    med = times[len(times) // 2]
    return {"median": B * T / med, "min": B * T / times[-1], "max": B * T / times[0], "cycles_per_game": T * (warmup_chunks + chunks)}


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
    ap.add_argument("--chunk", type=int, default=100, help="cycles per game of one timed call (the fresh-spawn figure is the first chunk)")
    ap.add_argument("--out", default=None, help="result file name under benchmarks/results (default env.json, env_quick.json with --quick)")
    ap.add_argument(
        "--actions", default=None, help="legal and / or uniform: random legal actions, uniformly random (unmasked) ones (default both; legal with --quick)"
    )
    ap.add_argument("--steady-cycles", type=int, default=None, help="timed cycles per game of the steady-state run (default 1000, 200 with --quick; 0: skip)")
    ap.add_argument("--warmup-cycles", type=int, default=None, help="cycles per game before the steady-state timing (default 300, 100 with --quick)")
    a = ap.parse_args(argv)
    kinds = (a.actions or ("legal" if a.quick else "legal,uniform")).split(",")
    for k in kinds:
        if k not in ACTIONS:
            ap.error(f"--actions: {k!r} is not one of {', '.join(ACTIONS)}")
    chunk = a.chunk
    steady = (200 if a.quick else 1000) if a.steady_cycles is None else a.steady_cycles
    warm = (100 if a.quick else 300) if a.warmup_cycles is None else a.warmup_cycles
    if steady < 0 or warm < 0:
        ap.error("--steady-cycles and --warmup-cycles must be >= 0")
    scen = a.scenarios.split(",")
    batches = [int(b) for b in a.batches.split(",")] if a.batches else ([1024] if a.quick else [1, 64, 1024, 8192, 16384])
    ndev = jax.device_count()
    rows = []
    for name in scen:
        env, params = jaxsoccer.make(name, obs=a.obs)
        P = env.layout.num_players
        for B in batches:
            keys = jax.random.split(jax.random.PRNGKey(0), B)
            for kind in kinds:
                init, run = make_steady(env, params, chunk, kind)
                modes = [("1 device", jax.jit(init), jax.jit(run))]
                if ndev > 1 and B % ndev == 0:
                    mesh = batch_mesh()
                    modes.append((f"{ndev} devices", shard_batched(init, mesh).sharded, shard_batched(run, mesh).sharded))
                    if a.quick:  # the library's default device configuration only
                        modes = modes[1:]
                for mode, init_fn, run_fn in modes:
                    carry0 = jax.block_until_ready(init_fn(keys))
                    t = time_compiled(run_fn, carry0)  # the first chunk from a fresh spawn
                    r = rate(B * chunk, t)
                    row = dict(
                        scenario=name,
                        obs=a.obs,
                        actions=kind,
                        players=P,
                        batch=B,
                        steps=chunk,
                        devices=mode,
                        env_steps_per_s=r,
                        player_steps_per_s=r["median"] * P,
                        compile_s=t["compile_s"],
                        run_s=t["median_s"],
                    )
                    msg = f"{name:5s} B={B:6d} {kind:7s} [{mode}]  fresh spawn ({chunk} cycles): {r['median']:12,.0f} env-steps/s (compile {t['compile_s']:.1f} s)"
                    if steady:
                        sr = steady_rate(init_fn, run_fn, keys, B, chunk, max(1, warm // chunk), max(1, steady // chunk))
                        row["steady_env_steps_per_s"] = sr
                        msg += f"; steady state: {sr['median']:12,.0f} env-steps/s"
                    rows.append(row)
                    print(msg, flush=True)
        loop = python_loop(env, params, 200 if a.quick else 1000)
        rows.append(dict(scenario=name, obs=a.obs, players=P, batch=1, devices="python loop", env_steps_per_s={"median": loop}))
        print(f"{name:5s} python loop over one env: {loop:,.0f} env-steps/s", flush=True)
    out = write_json(a.out or ("env.json" if not a.quick else "env_quick.json"), {"benchmark": "env_throughput", "machine": machine_info(), "results": rows})
    print("wrote", out)
    return rows


if __name__ == "__main__":
    main()
