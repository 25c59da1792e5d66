"""Shared benchmark plumbing: machine description, timing (median of >= 3 runs after a warm-up,
compile time apart), and atomic JSON output under benchmarks/results/."""

from __future__ import annotations

import json
import os
import platform
import statistics
import time

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def machine_info():
    import jax

    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "jax": jax.__version__,
        "backend": jax.default_backend(),
        "devices": jax.device_count(),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def time_compiled(fn, *args, reps=3):
    """Compile ``fn`` (a jitted function) for ``args``, warm it up once, then time ``reps`` runs.

    Returns dict(compile_s, median_s, min_s, max_s, runs)."""
    import jax

    t0 = time.perf_counter()
    compiled = fn.lower(*args).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(*args))  # warm-up
    runs = []
    for _ in range(max(3, reps)):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        runs.append(time.perf_counter() - t0)
    return {"compile_s": compile_s, "median_s": statistics.median(runs), "min_s": min(runs), "max_s": max(runs), "runs": runs}


def rate(work, timing):
    """Units of work per second: median, and the range from the slowest / fastest run."""
    return {"median": work / timing["median_s"], "min": work / timing["max_s"], "max": work / timing["min_s"]}


def write_json(name, payload):
    os.makedirs(RESULTS, exist_ok=True)
    path = os.path.join(RESULTS, name)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(payload, f, indent=1)
    os.replace(tmp, path)
    return path
