"""What the second CPU core buys: steady-state env-steps/s of one scenario in three configurations,
each in a fresh process (the thread pools of XLA's CPU backend are sized when JAX starts):

* ``1 core``: one JAX device, the process pinned to one core (``os.sched_setaffinity`` before
  JAX starts), the true single-core figure;
* ``1 device``: one JAX device on all cores (XLA's CPU backend runs the large loops of one
  program on its intra-op thread pool, so one device already uses more than one core: the
  ``cpu_cores_busy`` column says how many);
* ``N devices``: the library default, the batch split over one device per core (``shard_map``).

Rows give env-steps/s, the busy cores (process CPU time / wall time) and the speed-up over the
single core and over one device. Results: benchmarks/results/core_scaling.json.

    python -m benchmarks.core_scaling [--scenarios 1v0,1v1,2v2,4v5] [--batch 8192] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

CONFIGS = ("1 core", "1 device", "all devices")


def _child(scenario, config, B, T, chunks, actions):
    """Runs in a fresh process: time ``chunks`` calls of T cycles after one warm-up call."""
    if config == "1 core":
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    if config != "all devices":
        os.environ["JAXSOCCER_CPU_DEVICES"] = "1"
    import resource

    import jax

    import jaxsoccer
    from benchmarks.env_throughput import make_steady
    from jaxsoccer.util.parallel import shard_batched

    env, params = jaxsoccer.make(scenario)
    init, run = make_steady(env, params, T, actions)
    keys = jax.random.split(jax.random.PRNGKey(0), B)
    ndev = len(jax.devices())
    split = config == "all devices" and ndev > 1 and B % ndev == 0
    init_j, run_j = (shard_batched(init), shard_batched(run)) if split else (jax.jit(init), jax.jit(run))
    c = run_j(init_j(keys))
    jax.block_until_ready(c)
    r0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
    for _ in range(chunks):
        c = run_j(c)
    jax.block_until_ready(c)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return {
        "scenario": scenario,
        "config": config,
        "devices": ndev if split else 1,
        "cores_allowed": len(os.sched_getaffinity(0)),
        "batch": B,
        "actions": actions,
        "timed_cycles_per_game": chunks * T,
        "env_steps_per_s": chunks * T * B / wall,
        "cpu_cores_busy": cpu / wall,
    }


def measure(scenario, B, T, chunks, actions="legal", timeout=1800):
    rows = []
    for config in CONFIGS:
        code = f"import json; from benchmarks.core_scaling import _child; print('ROW', json.dumps(_child({scenario!r}, {config!r}, {B}, {T}, {chunks}, {actions!r})))"
        p = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        )
        line = [x for x in p.stdout.splitlines() if x.startswith("ROW ")]
        if p.returncode != 0 or not line:
            raise RuntimeError(f"core_scaling child {scenario} / {config} failed:\n{p.stderr[-3000:]}")
        rows.append(json.loads(line[-1][4:]))
    base = {r["config"]: r["env_steps_per_s"] for r in rows}
    for r in rows:
        r["speedup_over_1_core"] = r["env_steps_per_s"] / base["1 core"]
        r["speedup_over_1_device"] = r["env_steps_per_s"] / base["1 device"]
    return rows


def main(argv=None):
    from benchmarks.common import machine_info, write_json

    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", default="1v0,1v1,2v2,4v5")
    ap.add_argument("--batch", type=int, default=8192)
    ap.add_argument("--cycles", type=int, default=100, help="cycles per game of one timed call")
    ap.add_argument("--chunks", type=int, default=3, help="timed calls after the warm-up call")
    ap.add_argument("--actions", default="legal", choices=("legal", "uniform"))
    ap.add_argument("--quick", action="store_true", help="1v0 only, batch 1024, 20 cycles x 2")
    a = ap.parse_args(argv)
    if a.quick:
        scen, B, T, chunks = ["1v0"], 1024, 20, 2
    else:
        scen, B, T, chunks = a.scenarios.split(","), a.batch, a.cycles, a.chunks
    rows = []
    for s in scen:
        rs = measure(s, B, T, chunks, a.actions)
        rows += rs
        for r in rs:
            print(
                f"{s:<5} B={B} {r['config']:<12} ({r['devices']} device(s), {r['cores_allowed']} core(s) allowed): "
                f"{r['env_steps_per_s']:>11,.0f} env-steps/s, {r['cpu_cores_busy']:.2f} cores busy, "
                f"x{r['speedup_over_1_core']:.2f} over 1 core, x{r['speedup_over_1_device']:.2f} over 1 device"
            )
    path = write_json("core_scaling_quick.json" if a.quick else "core_scaling.json", {"benchmark": "core_scaling", "machine": machine_info(), "results": rows})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
