"""Learning results: run the paper configs at CPU-sized budgets and report, per config, the env
steps, wall time on this machine, the final greedy goal rate (or defense success rate) with its
95% CI over seeds and episodes, next to the paper's number and the scripted-NPC baseline.

    python -m benchmarks.learning [--configs dqn_1v0,ddqn_1v1] [--quick] [--runs DIR]
                                  [--steps N] [--seeds N] [--ingest NAME=RUN_DIR ...] [--plot-only]

``--steps`` / ``--seeds`` cap every config's budget (recorded in the row as ``budget_capped``, so
the table says when a figure comes from less than the config's own budget); ``--ingest`` takes a
finished ``python -m jaxsoccer.train`` folder of that config instead of running it again (its
``run.json`` wall time is reported, summed over the sessions of a resumed run, and further
evaluations saved beside ``eval.json`` as ``eval_*.json`` are added to the row).

Writes benchmarks/results/learning.json (merged with earlier results for configs not rerun; each
row keeps its training-time curve per log chunk and the across-seed estimate), redraws
benchmarks/results/learning_curves.png (one panel per config, the paper's figure and the target
as lines) and prints a Markdown table for the README. Each run goes through ``python -m jaxsoccer.train`` in a
subprocess (its own compile, as a user would run it the first time: with new, empty compilation
and trace caches); run folders go to ``--runs``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from benchmarks.common import RESULTS, machine_info, write_json

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# config -> (what it is compared with, paper figure, scripted baseline: (scenario, kind), target,
# the paper's figure as a number for the curves' plot (None: the paper gives none)). The targets
# are issue 18's: "baseline" means at or above the scripted players' rate in the same scenario.
CONFIGS = {
    "dqn_1v0": (
        "Double DQN (Polyak target, advantage learning 0.9, lr decay), 1v0, seed 002 actions",
        "seed 002: 98.45 %",
        ("1v0", "goal"),
        ("goal_rate", 0.95),
        0.9845,
    ),
    "ddqn_1v1": ("Double DQN, 1v1 vs scripted keeper", "seed 002: 66.7 %", ("1v1", "goal"), ("goal_rate", "baseline"), 0.667),
    "dqn_2v2": ("DQN 256-64, 2v2, agent + scripted mate", "seed 004: ~45 % (full state)", ("2v2", "goal"), ("goal_rate", 0.45), 0.45),
    "dqn_3v3": ("DQN 256-64, 3v3, agent + 2 scripted mates", "seed 004: ~27 % (full state)", ("3v3", "goal"), ("goal_rate", 0.27), 0.27),
    "defense_dqn": ("DQN defender, defense_1v2", "seed 001 DQN 110k: 51-76 %", ("1v2", "defense"), ("defense_success_rate", 0.76), 0.76),
    "defense_dueling_ddqn": ("Dueling DDQN defender, defense_1v2", "seed 001 DDQN 110k: 63-84 %", ("1v2", "defense"), ("defense_success_rate", 0.84), 0.84),
    "defense_ddpg": ("DDPG (argmax) defender, defense_1v2", "seed 001 DDPG 110k: 70-95 %", ("1v2", "defense"), ("defense_success_rate", 0.95), 0.95),
    "dqn_pixels_1v0": (
        "Dueling Double DQN (gamma 0.95, averaged parameters), small CNN on 84x84 pixels (4 frames), 1v0, 4 cycles per step",
        "seed 002: 98.45 %",
        ("1v0", "goal"),
        ("goal_rate", 0.90),
        0.9845,
    ),
    "pddpg_1v0": ("P-DDPG (low-level DASH/TURN/TACKLE/KICK), 1v0", "Hausknecht & Stone: scores reliably", ("1v0", "goal"), ("goal_rate", 0.90), None),
    "pqn_1v0": ("PQN (LayerNorm MLP, Q(lambda), 2048 envs), 1v0, seed 002 actions", "seed 002 (DQN): 98.45 %", ("1v0", "goal"), ("goal_rate", 0.95), 0.9845),
}


def npc_baseline(scenario, kind):
    path = os.path.join(RESULTS, "npc.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        sc = json.load(f)["scenarios"].get(scenario)
    if sc is None:
        return None
    return sc["goal_rate"] if kind == "goal" else 1.0 - sc["goal_rate"]


def _config_budget(name):
    from jaxsoccer.algos import config as C

    cfg = C.load_config(os.path.join(ROOT, "configs", f"{name}.yaml"))
    return cfg.train.total_env_steps, cfg.train.seeds, cfg.train.chunk_env_steps


def _last_training_rate(out, metric):
    """Mean over seeds of the last chunk's training-time (exploring) rate in metrics.csv."""
    import csv

    path = os.path.join(out, "metrics.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    last = max(int(r["chunk"]) for r in rows)
    vals = [float(r["goal_rate"]) for r in rows if int(r["chunk"]) == last and r.get("goal_rate") not in (None, "")]
    if not vals:
        return None
    rate = sum(vals) / len(vals)
    return rate if metric == "goal_rate" else 1.0 - rate  # defense success = 1 - goal rate


def _curve(out, metric):
    """The training-time (exploring) rate per log chunk from metrics.csv: env steps per seed, the
    mean over seeds and each seed's rate (defense runs: 1 - goal rate). Empty without a log."""
    import csv

    path = os.path.join(out, "metrics.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r.get("goal_rate") not in (None, "")]
    by_chunk = {}
    for r in rows:
        rate = float(r["goal_rate"])
        by_chunk.setdefault(int(r["chunk"]), []).append((int(r["seed"]), int(float(r["env_steps"])), rate if metric == "goal_rate" else 1.0 - rate))
    curve = []
    for c in sorted(by_chunk):
        pts = sorted(by_chunk[c])
        per_seed = [p[2] for p in pts]
        curve.append({"env_steps": max(p[1] for p in pts), "rate": sum(per_seed) / len(per_seed), "per_seed": per_seed})
    return curve


def _other_evals(out, metric):
    """Further evaluations of the run's saved policy kept beside ``eval.json`` as ``eval_*.json``
    (``python -m jaxsoccer.evaluate --run DIR --epsilon 0.05 --output DIR/eval_eps0.05.json``)."""
    rows = []
    for fn in sorted(os.listdir(out)):
        if fn.startswith("eval_") and fn.endswith(".json"):
            with open(os.path.join(out, fn)) as f:
                ev = json.load(f)
            if ev.get(metric) is None:  # not an evaluation report of this metric
                continue
            rows.append(
                {
                    "file": fn,
                    "eval_epsilon": ev.get("eval_epsilon", 0.0),
                    "episodes": ev.get("episodes"),
                    "value": ev.get(metric),
                    "ci95": ev.get(f"{metric}_ci95"),
                    "per_seed": ev.get(f"per_seed_{metric}"),
                }
            )
    return rows


def run_one(name, runs_dir, quick, steps=None, seeds=None, ingest=None):
    cfg = os.path.join(ROOT, "configs", f"{name}.yaml")
    if ingest:
        out = ingest
        with open(os.path.join(out, "run.json")) as f:
            info = json.load(f)
        wall = info.get("wall_time_total_s", info["wall_time_s"])  # a resumed run: all its sessions
    else:
        out = os.path.join(runs_dir, name)
        cmd = [sys.executable, "-m", "jaxsoccer.train", "--config", cfg, "--out", out, "--force", "--no-progress"]
        if quick:
            cmd += [
                "--set",
                "train.total_env_steps=20000",
                "--set",
                "train.chunk_env_steps=10000",
                "--set",
                "train.eval_episodes=200",
                "--set",
                "train.seeds=1",
            ]
        cfg_steps, cfg_seeds, cfg_chunk = _config_budget(name)
        if steps and steps < cfg_steps:
            cmd += ["--set", f"train.total_env_steps={steps}"]
            if steps < cfg_chunk:  # a chunk may not exceed the budget
                cmd += ["--set", f"train.chunk_env_steps={steps}"]
        if seeds and seeds < cfg_seeds:
            cmd += ["--set", f"train.seeds={seeds}"]
        t0 = time.time()
        with tempfile.TemporaryDirectory(prefix="jaxsoccer-cache-") as cache:  # cold, as a first run is
            env = dict(os.environ, JAXSOCCER_CACHE_DIR=cache)
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
        wall = time.time() - t0
        if proc.returncode != 0:
            return {"config": name, "error": (proc.stderr or proc.stdout)[-2000:], "wall_s": wall}
    with open(os.path.join(out, "eval.json")) as f:
        ev = json.load(f)
    with open(os.path.join(out, "run.json")) as f:
        run = json.load(f)
    what, paper, (bscen, bkind), _, _ = CONFIGS[name]
    metric = "defense_success_rate" if bkind == "defense" else "goal_rate"
    value = ev.get(metric)
    ci = ev.get(f"{metric}_ci95")
    base = npc_baseline(bscen, bkind)
    cfg_steps, cfg_seeds, _ = _config_budget(name)
    row = {
        "config": name,
        "what": what,
        "metric": metric,
        "value": value,
        "ci95": ci,
        "episodes": ev.get("episodes"),
        "seeds": run.get("seeds"),
        "env_steps_per_seed": run.get("total_env_steps_per_seed"),
        "env_steps_total": (run.get("total_env_steps_per_seed") or 0) * (run.get("seeds") or 1),
        "wall_s": round(wall, 1),
        "train_loop_s": run.get("train_loop_s"),
        "paper": paper,
        "npc_baseline": base,
        "quick": quick,
        "config_budget": {"total_env_steps": cfg_steps, "seeds": cfg_seeds},
        "budget_capped": bool(quick or (run.get("total_env_steps_per_seed") or 0) < cfg_steps or (run.get("seeds") or 1) < cfg_seeds),
        "training_rate_last_chunk": _last_training_rate(out, metric),
        "eval_epsilon": ev.get("eval_epsilon", 0.0),
        "other_evals": _other_evals(out, metric),
        "across_seeds": ev.get(f"{metric}_across_seeds"),
        "curve": _curve(out, metric),
    }
    return with_target(row)


def with_target(row):
    """The row with its config's current target and whether the greedy result meets it."""
    target = CONFIGS[row["config"]][3]
    row = {k: v for k, v in row.items() if k not in ("target", "target_met")}
    if target is not None and "error" not in row:
        tm, tv = target
        thr = row.get("npc_baseline") if tv == "baseline" else tv
        row["target"] = f"{tm} >= {thr:.3f}" if thr is not None else None
        row["target_met"] = bool(row.get("value") is not None and thr is not None and row["value"] >= thr)
    return row


def table(rows):
    lines = [
        "| config | setting | env steps (x seeds) | wall time | greedy result (95% CI) | training-time rate (last chunk) | paper | scripted baseline |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['config']} | failed | | {r['wall_s']:.0f} s | | | | |")
            continue
        ci = r["ci95"] or [float("nan"), float("nan")]
        label = "defense success" if r["metric"] == "defense_success_rate" else "goals"
        met = "" if "target_met" not in r else (" (target met)" if r["target_met"] else " (target missed)")
        if r.get("eval_epsilon"):
            met += f" (epsilon-greedy {r['eval_epsilon']:g})"
        ax = r.get("across_seeds") or {}
        if ax.get("ci95"):  # the t interval, shown clipped to 0-100 %
            lo, hi = max(0.0, ax["ci95"][0]), min(1.0, ax["ci95"][1])
            met += f"; across {ax['seeds']} seeds {100 * ax['mean']:.1f} % ({100 * lo:.1f}-{100 * hi:.1f})"
        for o in r.get("other_evals") or []:
            oci = o["ci95"] or [float("nan"), float("nan")]
            tag = f"epsilon-greedy {o['eval_epsilon']:g}" if o.get("eval_epsilon") else "greedy"
            met += f"; {tag}: {100 * o['value']:.1f} % ({100 * oci[0]:.1f}-{100 * oci[1]:.1f})"
        base = "" if r["npc_baseline"] is None else f"{100 * r['npc_baseline']:.1f} %"
        tr = r.get("training_rate_last_chunk")
        tr = "" if tr is None else f"{100 * tr:.1f} %"
        cap = r.get("config_budget") or {}
        steps = f"{r['env_steps_per_seed']:,} x {r['seeds']}"
        if r.get("budget_capped"):
            steps += f" (config: {cap.get('total_env_steps', 0):,} x {cap.get('seeds', 1)})"
        lines.append(
            f"| {r['config']} | {r['what']} | {steps} | {r['wall_s'] / 60:.1f} min | "
            f"{label} {100 * r['value']:.1f} % ({100 * ci[0]:.1f}-{100 * ci[1]:.1f}){met} | {tr} | {r['paper']} | {base} |"
        )
    return "\n".join(lines)


def plot(rows, path):
    """learning_curves.png: one panel per config, the training-time rate per chunk (mean over
    seeds, each seed thin), the final greedy result as a point at the run's end, the paper's
    figure and the target as horizontal lines. Panels of rows without a recorded curve say so."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if "error" not in r]
    n = len(rows)
    cols = 3
    nr = max(1, (n + cols - 1) // cols)
    fig, axes = plt.subplots(nr, cols, figsize=(4.2 * cols, 3.0 * nr), squeeze=False)
    for k, r in enumerate(rows):
        ax = axes[k // cols][k % cols]
        curve = r.get("curve") or []
        label = "defense success" if r["metric"] == "defense_success_rate" else "goal rate"
        if curve:
            x = [c["env_steps"] for c in curve]
            for s_i in range(len(curve[0]["per_seed"])):
                ax.plot(x, [c["per_seed"][s_i] if s_i < len(c["per_seed"]) else float("nan") for c in curve], lw=0.6, alpha=0.5, color="C0")
            ax.plot(x, [c["rate"] for c in curve], lw=1.6, color="C0", marker="." if len(x) < 3 else None, label="training (exploring)")
        else:
            ax.text(0.5, 0.5, "curve not recorded\n(row from an earlier run)", ha="center", va="center", transform=ax.transAxes, fontsize=8)
        end = r.get("env_steps_per_seed") or 0
        ax.plot([end], [r["value"]], "o", color="C3", label="greedy evaluation")
        ax.set_xlim(0, 1.05 * max([end] + [c["env_steps"] for c in curve]) or 1.0)
        paper = CONFIGS.get(r["config"], (None,) * 5)[4]
        if paper is not None:
            ax.axhline(paper, color="C2", ls="--", lw=1, label="paper")
        thr = r.get("target")
        if thr:
            ax.axhline(float(thr.split(">=")[1]), color="k", ls=":", lw=1, label="target")
        capped = " (capped)" if r.get("budget_capped") else ""
        ax.set_title(f"{r['config']}{capped}", fontsize=9)
        ax.set_xlabel("env steps per seed", fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.set_ylim(0, 1.02)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=6, loc="lower right")
    for k in range(n, nr * cols):
        axes[k // cols][k % cols].axis("off")
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False)
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--quick", action="store_true", help="tiny budgets: checks that every config runs")
    ap.add_argument("--runs", default=os.path.join(RESULTS, "runs"))
    ap.add_argument("--steps", type=int, default=None, help="cap: env steps per seed for every config run")
    ap.add_argument("--seeds", type=int, default=None, help="cap: seeds for every config run")
    ap.add_argument("--ingest", action="append", default=[], metavar="NAME=RUN_DIR", help="use a finished training folder of config NAME instead of running it")
    ap.add_argument("--plot-only", action="store_true", help="rebuild the table and learning_curves.png from learning.json, run nothing")
    a = ap.parse_args(argv)
    ingest = {}
    for item in a.ingest:
        n, sep, d = item.partition("=")
        if not sep or n not in CONFIGS or not os.path.exists(os.path.join(d, "eval.json")):
            ap.error(f"--ingest {item!r}: expected NAME=RUN_DIR with NAME in {', '.join(CONFIGS)} and RUN_DIR/eval.json present")
        ingest[n] = d
    for flag, v in (("--steps", a.steps), ("--seeds", a.seeds)):
        if v is not None and v < 1:
            ap.error(f"{flag} must be >= 1, got {v}")
    names = [n for n in a.configs.split(",") if n]
    bad = [n for n in names if n not in CONFIGS]
    if bad:
        ap.error(f"unknown config(s) {bad}; choose from {', '.join(CONFIGS)}")
    os.makedirs(a.runs, exist_ok=True)
    out_name = "learning_quick.json" if a.quick else "learning.json"
    prev, prev_machine = {}, None
    path = os.path.join(RESULTS, out_name)
    if os.path.exists(path):
        with open(path) as f:
            payload = json.load(f)
        prev, prev_machine = {r["config"]: r for r in payload.get("results", [])}, payload.get("machine")
    fig = os.path.join(RESULTS, "learning_quick_curves.png" if a.quick else "learning_curves.png")
    if a.plot_only:
        rows = [with_target(prev[k]) for k in CONFIGS if k in prev]  # targets as the configs now set them
        write_json(out_name, {"benchmark": "learning", "machine": prev_machine or machine_info(), "results": rows})
        plot(rows, fig)
        print(table(rows))
        return rows
    for n in names:
        print(f"== {n}", flush=True)
        r = run_one(n, a.runs, a.quick, a.steps, a.seeds, ingest.get(n))
        prev[n] = r
        print(json.dumps(r), flush=True)
        rows = [prev[k] for k in CONFIGS if k in prev]  # written after every run: a cut-off keeps the finished ones
        write_json(out_name, {"benchmark": "learning", "machine": machine_info(), "results": rows})
        plot(rows, fig)
    rows = [prev[k] for k in CONFIGS if k in prev]
    print(table(rows))
    return rows


if __name__ == "__main__":
    main()
