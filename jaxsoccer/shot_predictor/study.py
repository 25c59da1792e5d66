"""Seed 003's shot-success predictor study as one command:

    python -m jaxsoccer.shot_predictor --config configs/shot_predictor.yaml [--out DIR] [--results FILE]

For each dataset of the config (a recording method, ``attack`` or ``stationary``, against the
full-speed or a slower goalie; ``shot_predictor.record``) it records the shots, then runs repeated
stratified k-fold cross-validation of the seed's network and of logistic regression on every fold
at once, and reports per model the mean and standard deviation over the folds of accuracy,
precision, recall, F1 and ROC AUC (Table 4.3's shape), the corrected resampled t-test of network
vs logistic regression on each score, and the confusion matrices of the first repetition (every
shot predicted once, by the fold that held it out; Tables 4.1-4.2's shape). Then, for each
``deploy`` entry, AttackNN (``shot_predictor.deploy``): the model fitted on a whole dataset gates
the scripted attacker's planned shots in HFO's 1v1 against the same goalie, and the goal rate of
the first ``trials`` trials is compared with the ungated attacker's (two-proportion test).

Outputs (written atomically): ``OUT/shot_predictor.json`` and ``OUT/shot_predictor.md``, the
recorded shots as ``OUT/<dataset>.npz``; with ``--results FILE`` the report also goes to ``FILE``
(the committed ``benchmarks/results/shot_predictor.json``) and its table next to it as ``.md``.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from typing import Dict

import jax
import jax.numpy as jnp
import numpy as np
import yaml

from jaxsoccer.shot_predictor import deploy
from jaxsoccer.shot_predictor.crossval import corrected_t_test, cross_validate, scores
from jaxsoccer.shot_predictor.deploy import MODELS
from jaxsoccer.shot_predictor.record import FEATURES, METHODS, record_shots
from jaxsoccer.util.files import atomic_write_bytes, atomic_write_text
from jaxsoccer.util.provenance import code_version

DATASET_KEYS = {"name", "method", "goalie_speed", "shots", "seed"}
CV_KEYS = {"folds", "repeats", "seed", "net_epochs", "net_batch", "net_lr", "val_share", "C"}
DEPLOY_KEYS = {"name", "model", "train_on", "goalie_speed", "trials", "seed"}
TOP_KEYS = {"name", "datasets", "cv", "num_envs", "cycles", "deploy"}
METRICS = ("accuracy", "precision", "recall", "f1", "auc")


def load_config(path: str) -> Dict:
    """The study config, checked: unknown keys and bad values are named with what is allowed."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"config {path!r} does not exist")
    with open(path) as f:
        cfg = yaml.safe_load(f) or {}
    if not isinstance(cfg, dict):
        raise ValueError(f"{path}: a mapping of {', '.join(sorted(TOP_KEYS))} expected")
    bad = set(cfg) - TOP_KEYS
    if bad:
        raise ValueError(f"{path}: unknown key(s) {sorted(bad)}; allowed: {sorted(TOP_KEYS)}")
    ds = cfg.get("datasets")
    if not isinstance(ds, list) or not ds:
        raise ValueError(f"{path}: datasets must be a non-empty list of {{{', '.join(sorted(DATASET_KEYS))}}}")
    names = set()
    for d in ds:
        if not isinstance(d, dict) or set(d) - DATASET_KEYS or "name" not in d:
            raise ValueError(f"{path}: dataset {d!r}: allowed keys {sorted(DATASET_KEYS)} (name required)")
        if d.get("method") not in METHODS:
            raise ValueError(f"{path}: dataset {d['name']!r}: method = {d.get('method')!r}; allowed: {', '.join(METHODS)}")
        if d["name"] in names:
            raise ValueError(f"{path}: dataset name {d['name']!r} used twice")
        names.add(d["name"])
    for d in cfg.get("deploy", []) or []:
        if not isinstance(d, dict) or set(d) - DEPLOY_KEYS or "name" not in d:
            raise ValueError(f"{path}: deploy entry {d!r}: allowed keys {sorted(DEPLOY_KEYS)} (name required)")
        if d.get("model") not in MODELS:
            raise ValueError(f"{path}: deploy {d['name']!r}: model = {d.get('model')!r}; allowed: {', '.join(MODELS)}")
        if d.get("train_on") not in names:
            raise ValueError(f"{path}: deploy {d['name']!r}: train_on = {d.get('train_on')!r}; allowed: a dataset name ({', '.join(sorted(names))})")
    cv = cfg.get("cv", {}) or {}
    if set(cv) - CV_KEYS:
        raise ValueError(f"{path}: cv: unknown key(s) {sorted(set(cv) - CV_KEYS)}; allowed: {sorted(CV_KEYS)}")
    return cfg


def _summary(s):
    return {k: {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0} for k, v in s.items()}


def _confusion(prob, y, test_rows_of_first_repeat):
    """[[TN, FP], [FN, TP]] over the first repetition's held-out predictions."""
    pred = np.zeros(len(y), bool)
    for p, m in zip(prob, test_rows_of_first_repeat):
        pred[m] = p[m] >= 0.5
    yt = np.asarray(y).astype(bool)
    return [[int(np.sum(~pred & ~yt)), int(np.sum(pred & ~yt))], [int(np.sum(~pred & yt)), int(np.sum(pred & yt))]]


def analyse(x, y, cv: Dict) -> Dict:
    k, reps = int(cv.get("folds", 10)), int(cv.get("repeats", 10))
    t0 = time.perf_counter()
    r = cross_validate(
        x,
        y,
        k=k,
        repeats=reps,
        seed=int(cv.get("seed", 0)),
        net_epochs=int(cv.get("net_epochs", 30)),
        net_batch=int(cv.get("net_batch", 256)),
        net_lr=float(cv.get("net_lr", 0.003)),
        val_share=float(cv.get("val_share", 0.1)),
        C=float(cv.get("C", 1.0)),
    )
    cv_s = time.perf_counter() - t0
    per = {m: scores(r[m], y, r["test"]) for m in ("network", "logistic")}
    n_test = int(np.mean(r["test"].sum(1)))
    n_train = len(y) - n_test
    tests = {m: corrected_t_test(per["network"][m], per["logistic"][m], n_train, n_test) for m in METRICS}
    first = r["test"][:k]
    return {
        "folds": k,
        "repeats": reps,
        "cv_wall_s": round(cv_s, 1),
        "models": {m: _summary(per[m]) for m in per},
        "network_vs_logistic": tests,
        "confusion_first_repeat": {m: _confusion(r[m][:k], y, first) for m in ("network", "logistic")},
        "network_best_epoch": {"median": float(np.median(r["best_step"])), "min": int(r["best_step"].min()), "max": int(r["best_step"].max())},
    }


def table(report: Dict) -> str:
    lines = ["# Shot-success predictor (seed 003 section 4.1): repeated stratified CV", ""]
    lines.append(f"Features: {', '.join(FEATURES)}. Mean (sd) over the folds; p: the corrected resampled t-test, network vs logistic regression.")
    lines.append("")
    lines.append("| dataset | shots | goal share | model | " + " | ".join(METRICS) + " |")
    lines.append("|---|---|---|---|" + "---|" * len(METRICS))
    for name, d in report["datasets"].items():
        a = d["analysis"]
        for m in ("network", "logistic"):
            cells = [f"{a['models'][m][k]['mean']:.3f} ({a['models'][m][k]['std']:.3f})" for k in METRICS]
            lines.append(f"| {name} | {d['shots']:,} | {d['goal_share']:.3f} | {m} | " + " | ".join(cells) + " |")
        lines.append(f"| {name} | | | p (net vs LR) | " + " | ".join(f"{a['network_vs_logistic'][k]['p']:.3g}" for k in METRICS) + " |")
    lines.append("")
    lines.append("Confusion matrices, first repetition ([[TN, FP], [FN, TP]], label 1 = goal):")
    lines.append("")
    for name, d in report["datasets"].items():
        c = d["analysis"]["confusion_first_repeat"]
        lines.append(f"- {name}: network {c['network']}, logistic {c['logistic']}")
    if report.get("deploy"):
        lines += ["", "AttackNN: the scripted attacker's planned shots gated by the model (1v1 against the scripted goalie; goal % of trials, 95 % CI):", ""]
        lines.append("| gate | trained on | goalie speed | shots it rates < 0.5 | ungated goal % | gated goal % | p (two-proportion) |")
        lines.append("|---|---|---|---|---|---|---|")
        for name, d in report["deploy"].items():
            b, g = d["baseline"], d["gated"]
            lines.append(
                f"| {name} ({d['model']}) | {d['train_on']} | {d['goalie_speed']:g} | {100 * d['rated_below_threshold']:.1f} % | "
                f"{b['goal']:.1f} [{b['goal_ci95'][0]:.1f}-{b['goal_ci95'][1]:.1f}] ({b['trials']}) | {g['goal']:.1f} [{g['goal_ci95'][0]:.1f}-{g['goal_ci95'][1]:.1f}] ({g['trials']}) | {d['test']['p']:.3g} |"
            )
    return "\n".join(lines) + "\n"


def run(cfg: Dict, out: str, results: str = None, log=lambda s: print(s, file=sys.stderr)) -> Dict:
    os.makedirs(out, exist_ok=True)
    report = {"study": cfg.get("name", "shot_predictor"), "code_version": code_version(), "features": list(FEATURES), "datasets": {}}
    for d in cfg["datasets"]:
        rec = record_shots(
            d["method"],
            int(d.get("shots", 20000)),
            float(d.get("goalie_speed", 1.0)),
            int(cfg.get("num_envs", 1024)),
            int(cfg.get("cycles", 200)),
            int(d.get("seed", 0)),
            log=log,
        )
        buf = io.BytesIO()
        np.savez(buf, x=rec["x"], y=rec["y"], features=np.asarray(FEATURES))
        atomic_write_bytes(os.path.join(out, f"{d['name']}.npz"), buf.getvalue())
        log(f"{d['name']}: {rec['shots']} shots, goal share {rec['goal_share']:.3f}; cross-validating")
        entry = {k: rec[k] for k in ("shots", "goal_share", "env_steps", "wall_s")}
        entry.update(
            {"method": d["method"], "goalie_speed": float(d.get("goalie_speed", 1.0)), "analysis": analyse(rec["x"], rec["y"], cfg.get("cv", {}) or {})}
        )
        report["datasets"][d["name"]] = entry
    data = {d["name"]: np.load(os.path.join(out, f"{d['name']}.npz")) for d in cfg["datasets"]}
    gates = deploy.register_gates() if cfg.get("deploy") else {}
    baselines = {}
    report["deploy"] = {}
    for d in cfg.get("deploy", []) or []:
        speed, trials, seed = float(d.get("goalie_speed", 1.0)), int(d.get("trials", 2000)), int(d.get("seed", 0))
        x, y = data[d["train_on"]]["x"], data[d["train_on"]]["y"]
        gp = deploy.fit_gate(d["model"], x, y, seed)
        gate_fn = deploy.GATES[d["model"]]
        rated = np.asarray(jax.vmap(lambda f: gate_fn(gp, f))(jnp.asarray(x)))
        if (speed, trials, seed) not in baselines:
            log(f"deploy: the ungated attacker, goalie speed {speed:g}, {trials} trials")
            baselines[(speed, trials, seed)] = deploy.play(trials, speed, seed=seed)
        base = baselines[(speed, trials, seed)]
        log(f"deploy {d['name']}: the {d['model']}-gated attacker, goalie speed {speed:g}, {trials} trials")
        gated = deploy.play(trials, speed, gates[d["model"]], gp, seed=seed)
        report["deploy"][d["name"]] = {
            "model": d["model"],
            "train_on": d["train_on"],
            "goalie_speed": speed,
            "rated_below_threshold": float(np.mean(rated < 0.5)),
            "baseline": base,
            "gated": gated,
            "test": deploy.compare(base, gated),
        }
    text = json.dumps(report, indent=1)
    atomic_write_text(os.path.join(out, "shot_predictor.json"), text)
    atomic_write_text(os.path.join(out, "shot_predictor.md"), table(report))
    if results:
        atomic_write_text(results, text)
        atomic_write_text(os.path.splitext(results)[0] + ".md", table(report))
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m jaxsoccer.shot_predictor", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="study config (YAML), e.g. configs/shot_predictor.yaml")
    ap.add_argument("--out", default=None, help="output folder (default runs/<study name>)")
    ap.add_argument("--results", default=None, help="also write the report to this JSON file (and its table next to it)")
    a = ap.parse_args(argv)
    try:
        cfg = load_config(a.config)
    except (OSError, ValueError) as e:
        ap.error(str(e))
    out = a.out or os.path.join("runs", cfg.get("name", "shot_predictor"))
    report = run(cfg, out, a.results)
    print(table(report))
    return 0
