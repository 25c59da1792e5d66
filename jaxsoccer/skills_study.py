"""Seed 003's skill study as one command: train every learner of a skill, then compare them with
HFO's scripted behaviour on the same starts.

    python -m jaxsoccer.skills_study --config configs/studies/skills_go_to_ball.yaml [--out DIR] [--force]

The study config names the skill's training configs (``runs``: each a ``python -m
jaxsoccer.train`` config, trained into ``OUT/<name>``; a run folder that already holds a
complete run is reused, so an interrupted study resumes where it stopped), the scripted
baseline (a scenario override and the high-level action it repeats every cycle, e.g. HFO's
GO_TO_BALL) and the evaluation:

* **random starts**: ``eval.episodes`` trials of the skill's own spawn, the same starts (the same
  reset keys) for every method: success rate (Wilson 95 % interval), mean and standard deviation
  of the cycles to success, and the mean over the starts that every method with any success solved;
* **fixed starts** (seed 003's Table 4.4 shape): each start of ``fixed_starts`` (player position,
  body angle, ball position) played ``eval.fixed_trials`` times (the server's noise differs per
  trial): mean and variance of the cycles to success;
* **learning curves**: each run's chunk metrics (the exploring policy's success rate of the
  episodes that ended in the chunk) against env steps and wall time, one plot per skill.

Outputs (written atomically): ``OUT/skills.json``, ``OUT/skills.md`` and ``OUT/skills.png``; with
``--results FILE`` the report is also stored under the study's name in the JSON object ``FILE``
(other studies' entries kept), and its table and plot are copied next to it as ``<name>.md`` and
``<name>.png`` (the committed ones: ``benchmarks/results/skills.json``, ``skills_go_to_ball.*``,
``skills_shoot.*``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp
import numpy as np
import yaml

from jaxsoccer import registry
from jaxsoccer import train as T
from jaxsoccer.algos import config as C
from jaxsoccer.game.state import GOAL
from jaxsoccer.policies import load_policy
from jaxsoccer.util import compile_cache
from jaxsoccer.util.files import atomic_write_bytes, atomic_write_text, save_figure
from jaxsoccer.util.provenance import code_version
from jaxsoccer.util.stats import wilson_interval

STUDY_KEYS = ("name", "runs", "scripted", "eval", "fixed_starts")
EVAL_DEFAULTS = {"episodes": 1000, "max_steps": 330, "seed": 2026, "fixed_trials": 25}


def load_study(path: str) -> Dict:
    """The study config at ``path``, validated (unknown keys and missing files are refused)."""
    try:
        with open(path) as f:
            raw = yaml.safe_load(f.read())
    except OSError as e:
        raise ValueError(f"cannot read the study config {path!r}: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise ValueError(f"{path}: not valid YAML ({e})") from None
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: a study config is a mapping with keys {', '.join(STUDY_KEYS)}")
    bad = set(raw) - set(STUDY_KEYS)
    if bad:
        raise ValueError(f"{path}: unknown key(s) {', '.join(sorted(bad))}; allowed: {', '.join(STUDY_KEYS)}")
    runs = raw.get("runs") or []
    if not isinstance(runs, list) or not all(isinstance(r, dict) and set(r) == {"name", "config"} for r in runs):
        raise ValueError(f"{path}: runs must be a list of {{name, config}} entries, got {runs!r}")
    for r in runs:
        if not os.path.isfile(r["config"]):
            raise ValueError(f"{path}: run {r['name']!r}: no config file {r['config']!r}")
    ev = dict(EVAL_DEFAULTS)
    ev.update(raw.get("eval") or {})
    for k, v in ev.items():
        if k not in EVAL_DEFAULTS or not isinstance(v, int) or isinstance(v, bool) or v < (0 if k == "seed" else 1):
            raise ValueError(f"{path}: eval.{k} = {v!r}; allowed keys {', '.join(EVAL_DEFAULTS)}, each an integer >= 1 (seed >= 0)")
    sc = raw.get("scripted")
    if sc is not None and (not isinstance(sc, dict) or set(sc) - {"name", "scenario", "overrides", "action"} or "action" not in sc):
        raise ValueError(f"{path}: scripted must be {{name, scenario, overrides, action}} (action: a high-level action name), got {sc!r}")
    for s in raw.get("fixed_starts") or []:
        if not isinstance(s, dict) or set(s) != {"name", "player", "body", "ball"}:
            raise ValueError(f"{path}: each fixed start is {{name, player: [x, y], body: degrees, ball: [x, y]}}, got {s!r}")
    return dict(
        name=str(raw.get("name", os.path.splitext(os.path.basename(path))[0])), runs=runs, scripted=sc, eval=ev, fixed_starts=raw.get("fixed_starts") or []
    )


# ------------------------------------------------------------------------------------- playing
def play_first_episodes(env, params, policy, obs, states, keys, max_steps: int):
    """Play one trial from each of the given states (leading axis N) with ``policy(key, obs,
    state)``; returns host arrays ``status`` (N,) (0 = still running after ``max_steps``) and
    ``length`` (N,) cycles of the first trial."""

    def one(obs, state, key):
        def body(c, k):
            o, s, status, length = c
            ka, ks = jax.random.split(k)
            o2, s2, _, term, trunc, info = env.step(ks, s, policy(ka, o, s), params)
            first = (status == 0) & (term | trunc)
            status = jnp.where(first, info["status"].astype(jnp.int32), status)
            length = jnp.where(first, info["episode_stats"]["length"].astype(jnp.int32), length)
            return (o2, s2, status, length), None

        (_, _, status, length), _ = jax.lax.scan(body, (obs, state, jnp.int32(0), jnp.int32(0)), jax.random.split(key, max_steps))
        return status, length

    status, length = jax.device_get(jax.jit(jax.vmap(one))(obs, states, keys))
    return np.asarray(status), np.asarray(length)


def random_starts(env, params, n: int, seed: int):
    """``(obs, states, play keys)`` of ``n`` trials of the env's own spawn; the same for every
    method of a skill (the spawn reads only the key and the scenario's ranges)."""
    keys = jax.random.split(jax.random.PRNGKey(seed), 2 * n)
    obs, states = jax.vmap(env.reset, (0, None))(keys[:n], params)
    return obs, states, keys[n:]


def fixed_starts(env, params, start: Dict, n: int, seed: int):
    """``n`` copies of one hand-placed start (player 0 at ``player`` facing ``body`` degrees, the
    ball at rest at ``ball``), with their own play keys."""
    obs, states, keys = random_starts(env, params, n, seed)
    world = states.world
    pos = world.pos.at[:, 0].set(jnp.asarray(start["player"], world.pos.dtype))
    w = world.replace(
        pos=pos,
        vel=jnp.zeros_like(world.vel),
        body=world.body.at[:, 0].set(math.radians(float(start["body"]))),
        ball_pos=jnp.broadcast_to(jnp.asarray(start["ball"], world.pos.dtype), world.ball_pos.shape),
        ball_vel=jnp.zeros_like(world.ball_vel),
    )
    states = states.replace(world=w, ball_prev=w.ball_pos)
    states = jax.vmap(lambda s: env._trial_start_memory(s, params))(states)
    obs = jax.vmap(lambda s: env.observe(s, params))(states)
    return obs, states, keys


def _cycles(status, length):
    ok = status == GOAL
    c = length[ok].astype(np.float64)
    return {
        "trials": int(status.size),
        "successes": int(ok.sum()),
        "success_rate": float(ok.mean()) if status.size else float("nan"),
        "success_rate_ci95": list(wilson_interval(int(ok.sum()), int(status.size))),
        "mean_cycles_to_success": float(c.mean()) if c.size else None,
        "sd_cycles_to_success": float(c.std(ddof=1)) if c.size > 1 else None,
        "var_cycles_to_success": float(c.var(ddof=1)) if c.size > 1 else None,
    }


# ------------------------------------------------------------------------------------- methods
def scripted_method(spec: Dict):
    """``(env, params, policy)`` of the scripted baseline: the named high-level action every cycle."""
    env, params = registry.make(spec.get("scenario", "skill_go_to_ball"), **(spec.get("overrides") or {}))
    names = list(env.action_names)
    if spec["action"] not in names:
        raise ValueError(f"scripted.action {spec['action']!r} is not in the scenario's action set; allowed: {', '.join(names)}")
    idx = names.index(spec["action"])
    return env, params, lambda key, obs, state: jnp.full((env.num_agents,), idx, jnp.int32)


def learned_method(run_dir: str):
    """``(env, params, policy)`` of a trained run's greedy policy, with the legal-action mask of
    each state as in its training and evaluation (e.g. HFO's KICK only while kickable)."""
    pol = load_policy(run_dir)
    if pol.frame_stack != 1:
        raise ValueError(f"{run_dir} stacks {pol.frame_stack} frames; the skill study plays single-observation policies")
    return pol.env, pol.params, lambda key, obs, state: pol.step(key, obs, state, pol.init_carry(obs))


def train_run(name: str, config: str, out: str, force: bool, log) -> Dict:
    """Train one run into ``out`` unless a complete run is there; returns its run.json."""
    info_path = os.path.join(out, "run.json")
    cfg = C.load_config(config)
    if os.path.isfile(info_path) and not force:
        with open(info_path) as f:
            info = json.load(f)
        if info.get("status") == "complete":
            log(f"{name}: reusing the complete run in {out}")
            return info
    resume = T.prepare_out_dir(out, cfg, resume=os.path.isfile(os.path.join(out, "checkpoints", "latest.msgpack")) and not force, force=force)
    T.run_training(cfg, out, resume=resume, log=log)
    with open(info_path) as f:
        return json.load(f)


def learning_curve(run_dir: str) -> List[Dict]:
    rows = []
    with open(os.path.join(run_dir, "metrics.csv")) as f:
        for r in csv.DictReader(f):
            row = {k: float(r[k]) for k in ("env_steps", "goal_rate") if r.get(k) not in (None, "", "nan")}
            if r.get("wall_time") not in (None, "", "nan"):
                row["wall_time_s"] = float(r["wall_time"])  # since the run started, compile included
            rows.append(row)
    return rows


# ------------------------------------------------------------------------------------- the study
def run_study(study: Dict, out: str, force: bool = False, log=lambda s: print(s, file=sys.stderr)) -> Dict:
    os.makedirs(out, exist_ok=True)
    ev = study["eval"]
    methods, trained = {}, {}
    for r in study["runs"]:
        t0 = time.time()
        info = train_run(r["name"], r["config"], os.path.join(out, r["name"]), force, log)
        trained[r["name"]] = {
            "config": r["config"],
            "wall_time_s": info.get("wall_time_total_s", info.get("wall_time_s")),
            "compile_s": info.get("compile_s"),
            "env_steps_per_seed": info.get("total_env_steps_per_seed"),
            "steady_env_steps_per_s": info.get("steady_env_steps_per_s"),
            "this_session_s": round(time.time() - t0, 1),
        }
        methods[r["name"]] = learned_method(os.path.join(out, r["name"]))
    if study["scripted"] is not None:
        methods[study["scripted"].get("name", "scripted")] = scripted_method(study["scripted"])
    results = {"random_starts": {}, "fixed_starts": {}}
    solved = {}
    for name, (env, params, policy) in methods.items():
        obs, states, keys = random_starts(env, params, ev["episodes"], ev["seed"])
        status, length = play_first_episodes(env, params, policy, obs, states, keys, ev["max_steps"])
        results["random_starts"][name] = _cycles(status, length)
        solved[name] = (status, length)
        log(
            f"{name}: random starts {results['random_starts'][name]['success_rate']:.3f} success, {results['random_starts'][name]['mean_cycles_to_success']} cycles"
        )
        rows = {}
        for i, s in enumerate(study["fixed_starts"]):
            o, st, k = fixed_starts(env, params, s, ev["fixed_trials"], ev["seed"] + 1 + i)
            rows[s["name"]] = _cycles(*play_first_episodes(env, params, policy, o, st, k, ev["max_steps"]))
        results["fixed_starts"][name] = rows
    # the starts that every method with any success solved (a method that never succeeds would leave none)
    some = {n: v for n, v in solved.items() if np.any(v[0] == GOAL)}
    both = np.all([s == GOAL for s, _ in some.values()], axis=0) if some else np.zeros(0, bool)
    results["common_starts"] = {
        "methods": sorted(some),
        "starts": int(both.sum()),
        "mean_cycles": {n: float(ln[both].mean()) if both.any() and n in some else None for n, (_, ln) in solved.items()},
    }
    report = {
        "study": study["name"],
        "eval": ev,
        "fixed_starts": study["fixed_starts"],
        "trained": trained,
        "results": results,
        "curves": {n: learning_curve(os.path.join(out, n)) for n in trained},
        "machine": {"cpu_count": os.cpu_count(), "jax": jax.__version__},
        **code_version(),
    }
    atomic_write_text(os.path.join(out, "skills.json"), json.dumps(report, indent=2) + "\n")
    atomic_write_text(os.path.join(out, "skills.md"), markdown(report))
    plot(report, os.path.join(out, "skills.png"))
    return report


def _f(v, fmt="{:.1f}"):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v)


def markdown(rep: Dict) -> str:
    res, tr = rep["results"], rep["trained"]
    n = rep["eval"]["episodes"]
    lines = [f"### {rep['study']}: {n} random starts (the same for every method)", ""]
    lines += [
        "| method | success | 95 % CI | mean cycles to success (sd) | on the starts all solved (methods with any success) | training wall time (compile) | env steps |",
        "|---|---|---|---|---|---|---|",
    ]
    common = res["common_starts"]
    for name, r in res["random_starts"].items():
        t = tr.get(name, {})
        lo, hi = r["success_rate_ci95"]
        lines.append(
            f"| {name} | {r['success_rate']:.3f} | {lo:.3f}-{hi:.3f} | {_f(r['mean_cycles_to_success'])} ({_f(r['sd_cycles_to_success'])}) | "
            f"{_f(common['mean_cycles'].get(name))} ({common['starts']} starts) | {_f(t.get('wall_time_s'), '{:.0f} s')} ({_f(t.get('compile_s'), '{:.0f} s')}) | "
            f"{_f(t.get('env_steps_per_seed'), '{:,.0f}')} |"
        )
    if rep["fixed_starts"]:
        k = rep["eval"]["fixed_trials"]
        names = [s["name"] for s in rep["fixed_starts"]]
        lines += ["", f"Cycles to success from fixed starts ({k} trials each; mean / variance, successes):", ""]
        lines += ["| method | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
        for m, rows in res["fixed_starts"].items():
            cells = [f"{_f(rows[s]['mean_cycles_to_success'])} / {_f(rows[s]['var_cycles_to_success'])} ({rows[s]['successes']}/{k})" for s in names]
            lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot(rep: Dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, rows in rep["curves"].items():
        rows = [r for r in rows if "goal_rate" in r]
        if not rows:
            continue
        axes[0].plot([r["env_steps"] for r in rows], [r["goal_rate"] for r in rows], marker=".", label=name)
        axes[1].plot([r.get("wall_time_s", np.nan) for r in rows], [r["goal_rate"] for r in rows], marker=".", label=name)
    for name, r in rep["results"]["random_starts"].items():
        if name not in rep["curves"]:
            for ax in axes:
                ax.axhline(r["success_rate"], ls="--", color="grey", label=f"{name} (evaluated)")
    axes[0].set_xlabel("env steps")
    axes[1].set_xlabel("wall time (s, compile included)")
    for ax in axes:
        ax.set_ylabel("success rate (exploring policy, per chunk)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(rep["study"])
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def store_results(path: str, rep: Dict, out: str) -> None:
    """Merge ``rep`` into the results file ``path`` under its study name; copy its table and plot."""
    try:
        with open(path) as f:
            allrep = json.load(f)
    except (OSError, ValueError):
        allrep = {}
    allrep[rep["study"]] = rep
    atomic_write_text(path, json.dumps(allrep, indent=2) + "\n")
    folder = os.path.dirname(os.path.abspath(path))
    atomic_write_text(os.path.join(folder, rep["study"] + ".md"), markdown(rep))
    with open(os.path.join(out, "skills.png"), "rb") as f:
        data = f.read()
    atomic_write_bytes(os.path.join(folder, rep["study"] + ".png"), data)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m jaxsoccer.skills_study", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="study config (configs/studies/skills_*.yaml)")
    ap.add_argument("--out", default=None, help="output folder (default: runs/<study name>)")
    ap.add_argument("--force", action="store_true", help="retrain runs that are already complete")
    ap.add_argument("--results", default=None, help="also write the JSON here (e.g. benchmarks/results/skills.json)")
    args = ap.parse_args(argv)
    compile_cache.enable()
    try:
        study = load_study(args.config)
        out = args.out or os.path.join("runs", study["name"])
        rep = run_study(study, out, force=args.force)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.results:
        store_results(args.results, rep, out)
    print(markdown(rep))
    return 0


if __name__ == "__main__":
    sys.exit(main())
