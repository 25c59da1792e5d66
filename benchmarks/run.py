"""The benchmark suite: one command runs every benchmark, each in its own subprocess (so that peak
memory is per benchmark and compile caches do not leak between them), then writes
``benchmarks/results/SUMMARY.md`` with tables and ``throughput.png`` (throughput against batch size).

    python -m benchmarks.run            # the full suite (over an hour on 2 cores)
    python -m benchmarks.run --quick    # one batch size, one scenario per family, one seed (< 3 min)

Benchmarks: physics-only (physics_throughput), env per scenario and observation mode
(env_throughput), scripted-only games (npc_baselines --cost-only), end-to-end training
(train_throughput), compile time cold and warm (compile_time, full suite only), and the calibration workloads (calibration: point-mass toy, gymnax CartPole
when installed). Every figure is the median of >= 3 timed runs after a warm-up, with min and max;
compile time is reported apart. Ratios to the point-mass toy measured in the same run are given
because absolute numbers on a shared machine drift.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import jaxsoccer  # noqa: F401,E402  (the library's device configuration, reported in the machine line)
from benchmarks.common import RESULTS, machine_info, write_json

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name -> (module, full args, quick args, result file (full), result file (quick))
SUITE = {
    "calibration": ("benchmarks.calibration", [], ["--quick"], "calibration.json", "calibration_quick.json"),
    "physics": ("benchmarks.physics_throughput", [], ["--quick"], "physics.json", "physics_quick.json"),
    "env_high": (
        "benchmarks.env_throughput",
        ["--scenarios", "1v0,1v1,2v2,3v3,4v5", "--batches", "1024,8192"],
        ["--quick", "--scenarios", "1v1"],
        "env.json",
        "env_quick.json",
    ),
    "env_1v1_batches": (
        "benchmarks.env_throughput",
        ["--scenarios", "1v1", "--batches", "1,64,16384", "--out", "env_1v1_batches.json"],
        None,
        "env_1v1_batches.json",
        None,
    ),
    "env_low": (
        "benchmarks.env_throughput",
        ["--scenarios", "1v1,2v2", "--obs", "low_level", "--batches", "8192", "--out", "env_low.json"],
        None,
        "env_low.json",
        None,
    ),
    "env_pixels": (
        "benchmarks.env_throughput",
        ["--scenarios", "1v0,1v1", "--obs", "pixels", "--batches", "1024", "--out", "env_pixels.json"],
        None,
        "env_pixels.json",
        None,
    ),
    "npc": ("benchmarks.npc_baselines", ["--cost-only"], ["--cost-only", "--quick"], "npc.json", "npc.json"),
    "train": ("benchmarks.train_throughput", [], ["--quick"], "train.json", "train_quick.json"),
    "profile": ("benchmarks.profile_step", ["--scenarios", "1v1,2v2", "--planners"], None, "profile.json", None),
    "core_scaling": ("benchmarks.core_scaling", [], None, "core_scaling.json", None),
    "compile_time": ("benchmarks.compile_time", [], None, "compile_time.json", None),
}

_CHILD = (
    "import json, resource, runpy, sys, time\n"
    "mod, out = sys.argv[1], sys.argv[2]\n"
    "sys.argv = [mod] + sys.argv[3:]\n"
    "t = time.time()\n"
    "try:\n"
    "    runpy.run_module(mod, run_name='__main__')\n"
    "finally:\n"
    "    json.dump({'peak_rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 'wall_s': time.time() - t}, open(out, 'w'))\n"
)


def run_child(module, args):
    side = os.path.join(RESULTS, f".mem_{module.split('.')[-1]}_{os.getpid()}.json")
    cmd = [sys.executable, "-c", _CHILD, module, side] + list(args)
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    mem = {}
    if os.path.exists(side):
        with open(side) as f:
            mem = json.load(f)
        os.remove(side)
    return proc.returncode, proc.stdout, proc.stderr, mem


def _load(name):
    path = os.path.join(RESULTS, name)
    if name and os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    return None


def _fmt(x):
    return "" if x is None else f"{x:,.0f}"


def _when(d, key="machine"):
    """' (measured YYYY-MM-DD)' from a results file's machine line: SUMMARY.md can be rebuilt from
    files of different runs (``--only``), so each section says when its figures were taken."""
    m = (d or {}).get(key)
    return f" (measured {m['date'][:10]})" if isinstance(m, dict) and m.get("date") else ""


def summary(quick, mem):
    pick = (lambda full, q: q) if quick else (lambda full, q: full)
    lines = ["# Benchmark summary", ""]
    m = machine_info()
    lines += [
        f"Machine: {m['cpu']}, {m['cores']} cores, jax {m['jax']} ({m['backend']}, {m['devices']} devices), XLA_FLAGS={m['xla_flags']!r}; {m['date']}.",
        "",
    ]
    lines += ["Every figure: median of >= 3 timed runs after a warm-up (min-max in brackets); compile time apart.", ""]
    cal = _load(pick("calibration.json", "calibration_quick.json"))
    toy = {}
    if cal:
        r = cal["results"]
        lines += [f"## Calibration (same process and device configuration){_when(cal)}", "", "| workload | env-steps/s | compile s |", "|---|---|---|"]
        for k, v in (r.get("pointmass_toy") or {}).items():
            toy[k] = v["median"]
            lines.append(f"| point-mass toy, batch {r['batch']}, {k} | {_fmt(v['median'])} [{_fmt(v['min'])}-{_fmt(v['max'])}] | {v['compile_s']:.1f} |")
        gc = r.get("gymnax_cartpole") or {}
        lines.append(
            f"| gymnax CartPole, batch {r['batch']} | " + (gc["skipped"] + " | |" if "skipped" in gc else f"{_fmt(gc['median'])} | {gc['compile_s']:.1f} |")
        )
        if r.get("calib"):
            lines.append(f"| calib.py: 20 matmuls {r['calib']['calib_matmul_ms']} ms, 1e6 Python adds {r['calib']['calib_py_ms']} ms | | |")
        lines.append("")
    ph = _load(pick("physics.json", "physics_quick.json"))
    if ph:
        lines += [
            f"## Physics only (`physics.step` in a jitted scan, random commands){_when(ph)}",
            "",
            "| players | noise | batch | world-steps/s | compile s |",
            "|---|---|---|---|---|",
        ]
        for r in ph["results"]:
            w = r["world_steps_per_s"]
            lines.append(
                f"| {r['players']} | {'on' if r['noise'] else 'off'} | {r['batch']} | {_fmt(w['median'])} [{_fmt(w['min'])}-{_fmt(w['max'])}] | {r['compile_s']:.1f} |"
            )
        lines.append("")
    for fname, title in (
        (pick("env.json", "env_quick.json"), "high-level features"),
        (None if quick else "env_1v1_batches.json", "high-level features, 1v1 at more batch sizes"),
        (None if quick else "env_low.json", "low-level features"),
        (None if quick else "env_pixels.json", "pixels"),
    ):
        ev = _load(fname) if fname else None
        if not ev:
            continue
        lines += [
            f"## Environment, {title} (scripted NPCs; random legal or uniformly random actions){_when(ev)}",
            "",
            "| scenario | batch | devices | actions | steady-state env-steps/s | x toy (same devices) | fresh-spawn env-steps/s | compile s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in ev["results"]:
            e = r["env_steps_per_s"]
            st = r.get("steady_env_steps_per_s")
            ratio = ""
            if r["devices"] in toy:
                ratio = f"{(st or e)['median'] / toy[r['devices']]:.3f}"
            comp = f"{r['compile_s']:.1f}" if "compile_s" in r else ""
            rng = f" [{_fmt(e['min'])}-{_fmt(e['max'])}]" if "min" in e else ""
            steady = f"{_fmt(st['median'])} [{_fmt(st['min'])}-{_fmt(st['max'])}]" if st else ""
            lines.append(
                f"| {r['scenario']} | {r['batch']} | {r['devices']} | {r.get('actions', 'legal')} | {steady} | {ratio} | {_fmt(e['median'])}{rng} | {comp} |"
            )
        lines.append("")
    npc = _load("npc.json")
    if npc and npc.get("step_cost"):
        sc = npc["step_cost"]
        length = (npc.get("scenarios", {}).get("2v2") or {}).get("mean_length")
        lines += [
            f"## Scripted-only games (2v2, agent2d vs agent2d, physics noise on){_when(npc, 'step_cost_machine') or _when(npc)}",
            "",
            "| part | games-steps/s (batch %d) | episodes/s |" % sc["game_step"]["batch"],
            "|---|---|---|",
        ]
        for k, v in sc.items():
            eps = f"{v['games_per_s'] / length:,.0f}" if (length and k == "game_step") else ""
            lines.append(f"| {k} | {_fmt(v['games_per_s'])} | {eps} |")
        lines += [
            "",
            f"(episodes/s = game-steps/s / mean episode length {length:.1f} cycles from npc.json; real HFO: about 25 scripted 1v1 episodes/s)"
            if length
            else "",
            "",
        ]
    tr = _load(pick("train.json", "train_quick.json"))
    if tr:
        lines += [
            f"## End-to-end training (1v0, compiled loop){_when(tr)}",
            "",
            "| learner | seeds | env-steps/s | updates/s | compile + first chunk s |",
            "|---|---|---|---|---|",
        ]
        for r in tr["results"]:
            lines.append(
                f"| {r['variant']} | {r['seeds']} | {_fmt(r['env_steps_per_s'])} | {_fmt(r['updates_per_s'])} | {r['compile_plus_first_chunk_s']:.1f} |"
            )
        lines.append("")
    prof = None if quick else _load("profile.json")
    if prof:
        rows = prof["results"]
        scen = list(dict.fromkeys(r["scenario"] for r in rows))
        stages = list(dict.fromkeys(r["stage"] for r in rows))
        by = {(r["scenario"], r["stage"]): r for r in rows}
        lines += [
            f"## Where an env step's time goes (one device, batch {rows[0]['batch']}, mid-game states, random legal actions){_when(prof)}",
            "",
            "Each stage jitted and timed alone (it then writes its outputs to memory, which the fused step need not: the stages add up to more than the step). us per env step (share of the whole step):",
            "",
            "| stage | " + " | ".join(scen) + " |",
            "|---|" + "---|" * len(scen),
        ]
        for st in stages:
            cells = [f"{by[(sc, st)]['median_us_per_env_step']:.2f} ({100 * by[(sc, st)]['share_of_step']:.0f} %)" if (sc, st) in by else "" for sc in scen]
            lines.append(f"| {st} | " + " | ".join(cells) + " |")
        lines.append("")
    cs = _load(pick("core_scaling.json", "core_scaling_quick.json"))
    if cs:
        lines += [
            f"## What the second core buys (steady state, batch {cs['results'][0]['batch']}, {cs['results'][0]['actions']} actions){_when(cs)}",
            "",
            "One JAX device already runs its large loops on XLA's intra-op thread pool (more than one core busy); "
            "the single-core figure pins the process to one core.",
            "",
            "| scenario | configuration | env-steps/s | cores busy | x over 1 core | x over 1 device |",
            "|---|---|---|---|---|---|",
        ]
        for r in cs["results"]:
            lines.append(
                f"| {r['scenario']} | {r['config']} ({r['devices']} device(s)) | {_fmt(r['env_steps_per_s'])} | {r['cpu_cores_busy']:.2f} | "
                f"{r['speedup_over_1_core']:.2f} | {r['speedup_over_1_device']:.2f} |"
            )
        lines.append("")
    ct = None if quick else _load("compile_time.json")
    if ct:
        lines += [
            f"## Compile time of the batched env step (batch {ct['rows'][0]['batch']}, one device, fresh processes; s){_when(ct)}",
            "",
            "Warm: a second process with the caches of the first. Trace cache: jaxsoccer.util.trace_cache, on in the CLIs.",
            "",
            "| scenario | opt level | cold: lower + compile | warm, compilation cache | cold, trace cache on | warm, trace cache on | HLO instructions |",
            "|---|---|---|---|---|---|---|",
        ]
        both = lambda r: f"{r['lower_s']:.1f} + {r['compile_s']:.1f} = {r['total_s']:.1f}"
        for r in ct["rows"]:
            tc = [both(r[k]) if k in r else "" for k in ("cold_trace_cache", "warm_trace_cache")]
            lines.append(
                f"| {r['scenario']} | {r['opt_level']} | {both(r['cold'])} | {both(r['warm'])} | {tc[0]} | {tc[1]} | {r['cold']['hlo_instructions']:,} |"
            )
        lines.append("")
    if mem:
        lines += ["## Peak memory and wall time per benchmark process", "", "| benchmark | peak RSS MB | wall s |", "|---|---|---|"]
        for k, v in mem.items():
            lines.append(f"| {k} | {v.get('peak_rss_mb', float('nan')):.0f} | {v.get('wall_s', float('nan')):.0f} |")
        lines.append("")
    lines += ["## Targets (issues 5 and 17) against the results files", ""]
    if ev := _load(pick("env.json", "env_quick.json")):
        fig = lambda r: (r.get("steady_env_steps_per_s") or r["env_steps_per_s"])["median"]
        rows = [r for r in ev["results"] if r["devices"] != "python loop"]
        at = {(r["scenario"], r.get("actions", "legal"), r["batch"], r["devices"]): fig(r) for r in rows}
        split = sorted({r["devices"] for r in rows if r["devices"] != "1 device"})
        default = split[-1] if split else "1 device"  # the library's default: every local device
        bt = 8192 if any(r["batch"] == 8192 for r in rows) else max((r["batch"] for r in rows), default=0)  # the targets' batch (--quick: its one)
        for scen, target in (("1v1", 1_000_000), ("2v2", 300_000), ("4v5", 100_000)):
            for kind in ("legal", "uniform"):
                b = at.get((scen, kind, bt, default))
                if b is None:
                    continue
                lines.append(
                    f"- {scen}, {kind} actions, batch {bt}, {default} (steady state where measured): {_fmt(b)} env-steps/s (target {_fmt(target)}; {b / target:.0%} of it)"
                    + (f"; {b / toy[default]:.1%} of the point-mass toy on {default} (target 25 %)" if scen == "1v1" and default in toy else "")
                )
        for (scen, kind, B, dev), one in sorted(at.items()):
            two = at.get((scen, kind, B, default))
            if dev == "1 device" and B == bt and two and default != dev:
                lines.append(f"- scaling 1 -> {default}, {scen}, {kind} actions, batch {bt}: {two / one:.2f}x (target >= 1.7x)")
    if ct := (None if quick else _load("compile_time.json")):
        for r in ct["rows"]:
            warm = r.get("warm_trace_cache") or r["warm"]
            lines.append(
                f"- compile of env.step, {r['scenario']}: cold {r['cold']['total_s']:.1f} s (target <= 15 s), warm {warm['total_s']:.1f} s (target <= 3 s)"
            )
    if tr:
        by = {(r["variant"], r["seeds"]): r for r in tr["results"]}
        one, eight = by.get(("dqn", 1)), by.get(("dqn", 8))
        if one:
            lines.append(f"- cold compile of the DQN training loop: compile + first chunk {one['compile_plus_first_chunk_s']:.1f} s (target 30 s)")
        if one and eight:
            lines.append(
                f"- 8 seeds at once take {8 * one['env_steps_per_s'] / eight['env_steps_per_s']:.1f}x the time of one for the same steps per seed (target <= 4x)"
            )
    lj = _load("learning.json")
    lr = {r["config"]: r for r in (lj or {}).get("results", [])}.get("dqn_1v0")
    if lr:
        lines.append(
            f"- DQN on 1v0: greedy goal rate {100 * lr['value']:.1f} % after {lr['env_steps_per_seed']:,} env steps in {lr['wall_s'] / 60:.1f} min wall (target >= 95 % in <= 3 min; from learning.json)"
        )
    lines.append("")
    text = "\n".join(lines)
    tmp = os.path.join(RESULTS, "SUMMARY.md.tmp")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(RESULTS, "SUMMARY.md" if not quick else "SUMMARY_quick.md"))
    plot(quick)
    return text


def plot(quick):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ev = _load("env_quick.json" if quick else "env.json")
    ph = _load("physics_quick.json" if quick else "physics.json")
    if not ev and not ph:
        return
    fig, ax = plt.subplots(figsize=(7, 4.5))
    series = {}
    extra = None if quick else _load("env_1v1_batches.json")
    for r in (ev or {}).get("results", []) + (extra or {}).get("results", []):
        if r["devices"] == "python loop" or r.get("actions", "legal") != "legal":
            continue
        series.setdefault(f"env {r['scenario']} ({r['devices']})", []).append((r["batch"], (r.get("steady_env_steps_per_s") or r["env_steps_per_s"])["median"]))
    for r in (ph or {}).get("results", []):
        if not r["noise"]:
            series.setdefault(f"physics {r['players']} players", []).append((r["batch"], r["world_steps_per_s"]["median"]))
    for k, pts in series.items():
        pts.sort()
        ax.plot(
            [p[0] for p in pts],
            [p[1] for p in pts],
            marker="s" if k.startswith("physics") else "o",
            linestyle="--" if k.startswith("physics") else ("-" if "2 devices" in k else ":"),
            label=k,
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("batch size (games)")
    ax.set_ylabel("steps per second")
    ax.set_title("jaxsoccer throughput on this machine")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out = os.path.join(RESULTS, "throughput_quick.png" if quick else "throughput.png")
    fig.savefig(out + ".tmp.png", dpi=110)
    os.replace(out + ".tmp.png", out)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m benchmarks.run")
    ap.add_argument("--quick", action="store_true", help="one batch size, one scenario per family, one seed (CI smoke check)")
    ap.add_argument("--only", default=None, help=f"comma-separated subset of {', '.join(SUITE)}")
    a = ap.parse_args(argv)
    names = list(SUITE) if a.only is None else a.only.split(",")
    bad = [n for n in names if n not in SUITE]
    if bad:
        ap.error(f"unknown benchmark(s) {bad}; choose from {', '.join(SUITE)}")
    if a.quick and a.only is not None:
        full_only = [n for n in names if SUITE[n][2] is None]
        if full_only:
            ap.error(
                f"benchmark(s) {', '.join(full_only)} have no --quick form; run them without --quick, or choose from {', '.join(n for n in SUITE if SUITE[n][2] is not None)}"
            )
    os.makedirs(RESULTS, exist_ok=True)
    mem = {}
    failed = []
    prev = _load("suite_quick.json" if a.quick else "suite.json") if a.only else None
    mem.update((prev or {}).get("memory", {}))  # --only: keep the other benchmarks' figures
    t0 = time.time()
    for n in names:
        module, full, quick, _, _ = SUITE[n]
        args = quick if a.quick else full
        if args is None:
            continue
        print(f"== {n}: python -m {module} {' '.join(args)}", flush=True)
        rc, out, err, m = run_child(module, args)
        print(out[-3000:], flush=True)
        mem[n] = m
        if rc != 0:
            failed.append(n)
            print(f"!! {n} failed (exit {rc}):\n{err[-3000:]}", flush=True)
    write_json("suite_quick.json" if a.quick else "suite.json", {"machine": machine_info(), "memory": mem, "failed": failed, "wall_s": time.time() - t0})
    text = summary(a.quick, mem)
    print(text)
    print(f"suite finished in {time.time() - t0:.0f} s" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
