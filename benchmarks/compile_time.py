"""Compile time of the batched env step, cold and with the persistent cache warm (issue 17 item 6).

For each scenario, two fresh processes share one new, empty cache directory:

* ``cold``: ``jax.jit(jax.vmap(env.step))`` lowered (tracing the Python into a jaxpr and MLIR)
  and compiled by XLA, with nothing in the cache (the compiled program is then stored in it);
* ``warm``: the same program in a second process, whose XLA compile is a cache load. The
  tracing is not cached by JAX: a warm process pays it again;
* ``cold_trace_cache`` / ``warm_trace_cache``: the same two processes with jaxsoccer's trace
  cache on too (:mod:`jaxsoccer.util.trace_cache`, as in the CLIs): the first traces, exports
  and stores the program, the second loads it and skips the tracing.

Rows give the lowering and compile seconds of each, their total, the post-optimisation HLO
instruction count (the program's size, which XLA's compile time follows) and the compiled step's
run time (median of 10 calls from the spawn states, after one warm-up). One device, the default
action set, uniformly random actions as the example inputs. ``--opt-levels default,1`` repeats
every row with XLA's backend optimisation level set per program (``compiler_options``), to weigh
its compile time against its run time. Results: benchmarks/results/compile_time.json.

    python -m benchmarks.compile_time [--scenarios 1v0,1v1,2v2,3v3,4v5] [--batch 8192] [--opt-levels default,1]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

SCENARIOS = "1v0,1v1,2v2,3v3,4v5"


def _child(scenario, B, cache, level, traces):
    """Runs in a fresh process with the cache at ``cache``: lower and compile one step (with the
    trace cache on where ``traces``)."""
    import time

    os.environ["JAXSOCCER_CPU_DEVICES"] = "1"
    import jax

    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    import jaxsoccer
    from jaxsoccer.util import trace_cache

    env, params = jaxsoccer.make(scenario)
    keys = jax.random.split(jax.random.PRNGKey(0), B)
    _, states = jax.vmap(lambda k: env.reset(k, params))(keys)
    actions = jax.vmap(lambda k: env.action_space(params).sample(k))(keys)
    opts = {} if level == "default" else {"xla_backend_optimization_level": int(level)}
    batched = jax.vmap(env.step, in_axes=(0, 0, 0, None))
    args = (keys, states, actions, params)
    t0 = time.perf_counter()
    if traces:
        trace_cache.enable(os.path.join(cache, trace_cache.SUBDIR))
        step = trace_cache.jit(batched, args, key=f"benchmarks.compile_time|make({scenario!r}).step, vmapped", compiler_options=opts)
    else:
        step = jax.jit(batched, compiler_options=opts)
    lowered = step.lower(*args)
    t1 = time.perf_counter()
    compiled = lowered.compile()
    t2 = time.perf_counter()
    hlo = sum(1 for line in compiled.as_text().splitlines() if " = " in line)
    jax.block_until_ready(compiled(keys, states, actions, params))
    runs = []
    for _ in range(10):
        t = time.perf_counter()
        jax.block_until_ready(compiled(keys, states, actions, params))
        runs.append(time.perf_counter() - t)
    run_ms = 1e3 * sorted(runs)[len(runs) // 2]
    print(json.dumps({"lower_s": t1 - t0, "compile_s": t2 - t1, "total_s": t2 - t0, "hlo_instructions": hlo, "step_ms": run_ms}))


def _run(scenario, B, cache, level, traces=False):
    cmd = [sys.executable, "-m", "benchmarks.compile_time", "--child", scenario, "--batch", str(B), "--cache", cache, "--level", level]
    cmd += ["--traces"] if traces else []
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", default=SCENARIOS)
    ap.add_argument("--batch", type=int, default=8192)
    ap.add_argument("--opt-levels", default="default", help="comma-separated XLA backend optimisation levels: default, 0-3 (default: default)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--level", default="default", help=argparse.SUPPRESS)
    ap.add_argument("--cache", help=argparse.SUPPRESS)
    ap.add_argument("--traces", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.batch < 1:
        ap.error(f"--batch {args.batch}: must be a positive number of games")
    levels = [x.strip() for x in args.opt_levels.split(",") if x.strip()]
    bad = [x for x in levels if x != "default" and x not in ("0", "1", "2", "3")]
    if bad or not levels:
        ap.error(f"--opt-levels {args.opt_levels!r}: expected a comma-separated list of default, 0, 1, 2, 3")
    if args.child:
        return _child(args.child, args.batch, args.cache, args.level, args.traces)

    from benchmarks.common import machine_info, write_json

    rows = []
    for scenario in [s.strip() for s in args.scenarios.split(",") if s.strip()]:
        for level in levels:
            with tempfile.TemporaryDirectory(prefix="jaxsoccer-cache-") as cache:
                cold = _run(scenario, args.batch, cache, level)
                warm = _run(scenario, args.batch, cache, level)
            with tempfile.TemporaryDirectory(prefix="jaxsoccer-cache-") as cache:
                cold_t = _run(scenario, args.batch, cache, level, traces=True)
                warm_t = _run(scenario, args.batch, cache, level, traces=True)
            rows.append(
                {
                    "scenario": scenario,
                    "batch": args.batch,
                    "opt_level": level,
                    "cold": cold,
                    "warm": warm,
                    "cold_trace_cache": cold_t,
                    "warm_trace_cache": warm_t,
                }
            )
            print(
                f"{scenario} (opt level {level}): cold {cold['lower_s']:.1f} s lowering + {cold['compile_s']:.1f} s compiling = {cold['total_s']:.1f} s "
                f"({cold['hlo_instructions']:,} HLO instructions); warm compilation cache {warm['lower_s']:.1f} + {warm['compile_s']:.1f} = {warm['total_s']:.1f} s; "
                f"with the trace cache: cold {cold_t['total_s']:.1f} s, warm {warm_t['lower_s']:.1f} + {warm_t['compile_s']:.1f} = {warm_t['total_s']:.1f} s; "
                f"step {cold['step_ms']:.1f} ms ({args.batch / cold['step_ms'] * 1e3:,.0f} env-steps/s; from the cached trace {warm_t['step_ms']:.1f} ms)",
                flush=True,
            )
    path = write_json("compile_time.json", {"machine": machine_info(), "rows": rows})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
