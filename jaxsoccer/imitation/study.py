"""Seed 000's study end to end: record -> train -> deploy -> evaluate, each stage resumable.

    python -m jaxsoccer.imitation --config configs/imitation_3v3.yaml [--out runs/imitation_3v3]

1. **record** the scripted defence (``imitation.record``) into ``OUT/demos`` (kept when complete);
2. **train** one Double-DQN run per learned configuration on the offline learning environment
   (``imitation.ole``; a ``python -m jaxsoccer.train`` run folder in ``OUT/runs/NAME``, reused
   when complete), and score it on the held-out trials: per-class precision / recall / F1;
3. **deploy** every configuration as the defenders' module (``imitation.deploy``) and **evaluate**
   it against the scripted offense in games of ``eval.game_trials`` trials;
4. write ``OUT/imitation.json`` (+ ``.md`` tables, and the F1-vs-goal-difference plot ``.png``).

A configuration: ``{name, kind}`` with kind ``expert`` (Baseline 1), ``always_handover``
(Baseline 2), or a learned kind (``block1``, ``block2``, ``flat``: ``scope`` and ``lambda: [l1,
l2]`` of its OLE; ``structured``: ``block1`` and ``block2`` name two learned configurations whose
networks it deploys together). A learned configuration may set its own ``ole: {tau, balance,
max_steps}`` over the study's.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import sys
import time
from typing import Dict, List

import numpy as np
import yaml

from jaxsoccer import train as T
from jaxsoccer.algos import config as C
from jaxsoccer.imitation import deploy, ole
from jaxsoccer.imitation import record as rec
from jaxsoccer.util.files import atomic_write_text, save_figure
from jaxsoccer.util.provenance import code_version

LEARNED = ("block1", "block2", "flat")
SCOPE_OF = {"block1": ("block1_full", "block1_reduced"), "block2": ("block2",), "flat": ("flat",)}
STUDY_KEYS = {"name", "record", "ole", "learner", "configurations", "eval"}


def load_study(path: str) -> Dict:
    """Read and check a study config (see the module docstring); errors name the bad entry."""
    if not os.path.isfile(path):
        raise ValueError(f"study config {path!r} does not exist")
    with open(path) as f:
        s = yaml.safe_load(f)
    if not isinstance(s, dict):
        raise ValueError(f"{path}: expected a mapping with keys {sorted(STUDY_KEYS)}")
    bad = set(s) - STUDY_KEYS
    if bad or not {"record", "learner", "configurations", "eval"} <= set(s):
        raise ValueError(f"{path}: keys {sorted(s)}; allowed {sorted(STUDY_KEYS)} (record, learner, configurations and eval required)")
    names = set()
    for c in s["configurations"]:
        if not isinstance(c, dict) or "name" not in c or c.get("kind") not in deploy.KINDS:
            raise ValueError(f"{path}: configuration {c!r} needs a name and a kind in {deploy.KINDS}")
        if c["name"] in names:
            raise ValueError(f"{path}: configuration name {c['name']!r} appears twice")
        names.add(c["name"])
        if c["kind"] in LEARNED:
            if c.get("scope") not in SCOPE_OF[c["kind"]]:
                raise ValueError(f"{path}: configuration {c['name']!r} (kind {c['kind']}) needs scope in {SCOPE_OF[c['kind']]}, got {c.get('scope')!r}")
            extra = c.get("ole", {})
            if not isinstance(extra, dict) or set(extra) - {"tau", "balance", "max_steps"}:
                raise ValueError(
                    f"{path}: configuration {c['name']!r}: ole may set tau, balance and max_steps only (the split and folding are the study's), got {extra!r}"
                )
            lam = c.get("lambda", [0.0, 0.0])
            if not (isinstance(lam, list) and len(lam) == 2 and all(isinstance(v, (int, float)) and v >= 0 for v in lam)):
                raise ValueError(f"{path}: configuration {c['name']!r}: lambda must be [lambda1, lambda2] >= 0, got {lam!r}")
    for c in s["configurations"]:
        if c["kind"] == "structured":
            for b in ("block1", "block2"):
                ref = next((d for d in s["configurations"] if d["name"] == c.get(b)), None)
                if ref is None or ref["kind"] != b:
                    raise ValueError(f"{path}: structured configuration {c['name']!r}: {b} must name a configuration of kind {b}, got {c.get(b)!r}")
    # the learner must be a valid training config once the env is set
    C.from_dict(_train_dict(s, "/nonexistent", {"scope": "flat", "lambda": [0, 0]}))
    return s


def _train_dict(study: Dict, demos: str, conf: Dict) -> Dict:
    learner = copy.deepcopy(study["learner"])
    o = dict(study.get("ole", {}))
    o.update(conf.get("ole", {}))  # a configuration's own episode settings
    o.update(data=demos, scope=conf["scope"], lambda1=float(conf.get("lambda", [0, 0])[0]), lambda2=float(conf.get("lambda", [0, 0])[1]))
    learner["env"] = {"scenario": "ole", "overrides": o, "imports": ["jaxsoccer.imitation.ole"]}
    return learner


def _ole_args(study: Dict) -> Dict:
    o = study.get("ole", {})
    return {k: o[k] for k in ("holdout_every", "min_share") if k in o}


def held_out_report(demos_dir: str, study: Dict, conf: Dict, run_dir: str) -> Dict:
    """Per-class precision / recall / F1 of a run's greedy network on the held-out trials."""
    args = _ole_args(study)
    env, _ = ole.make_ole(demos_dir, scope=conf["scope"], split="train", **args)
    test = ole.load_demonstrations(demos_dir, split="test", holdout_every=args.get("holdout_every", 10))
    folded = ()
    if conf["scope"] == "block1_reduced":
        train = ole.load_demonstrations(demos_dir, split="train", holdout_every=args.get("holdout_every", 10))
        folded = ole.minority_classes(train, args.get("min_share", 0.05))
    mask, labels, names = ole.scope_labels(test, conf["scope"], folded)
    net, params = deploy.load_net(run_dir, conf["scope"], env.class_names)
    pred = deploy.predict(net, params, test.obs[mask])
    rep = deploy.class_report(labels[mask], pred, names)
    rep["classes_folded"] = [test.block1_names[k] if isinstance(k, (int, np.integer)) else k for k in folded]
    return rep


def train_run(conf: Dict, cfg: C.Config, run_dir: str, force: bool, log) -> float:
    """Train ``cfg`` into ``run_dir`` unless a complete run of it is there (an interrupted one is
    resumed from its checkpoint); returns the run's wall time."""
    info_path = os.path.join(run_dir, "run.json")
    if os.path.isfile(info_path) and not force:
        with open(info_path) as f:
            info = json.load(f)
        old = os.path.join(run_dir, "config.yaml")
        diff = T._config_diff(C.load_config(old), cfg) if os.path.isfile(old) else ["config.yaml missing"]
        if diff:
            raise ValueError(f"{run_dir} holds a run of another config (it differs in {', '.join(diff)}); pass --force to retrain it, or choose another --out")
        if info.get("status") == "complete":
            log(f"[imitation] {conf['name']}: reusing the complete run in {run_dir}")
            return float(info.get("wall_time_total_s", info.get("wall_time_s", 0.0)))
    log(f"[imitation] training {conf['name']} ({conf['scope']}, lambda {conf.get('lambda', [0, 0])})")
    t0 = time.time()
    resume = T.prepare_out_dir(run_dir, cfg, resume=os.path.isfile(os.path.join(run_dir, "checkpoints", "latest.msgpack")) and not force, force=force)
    T.run_training(cfg, run_dir, resume=resume, progress=False, log=log)
    return time.time() - t0


def _file_digest(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:16]


def evaluation(path: str, ev: Dict, env, eparams, module_params, force: bool, log, name: str, kind: str, policies=()) -> Dict:
    """:func:`deploy.evaluate_team` of one configuration, stored in ``path`` (reused when there
    with the same settings and the same networks: ``policies``, their policy files)."""
    settings = {k: ev.get(k, d) for k, d in (("trials", 16_000), ("game_trials", 20), ("num_envs", 800), ("seed", 2026))}
    settings["networks"] = [_file_digest(p) for p in policies]
    if os.path.isfile(path) and not force:
        with open(path) as f:
            old = json.load(f)
        if old.get("settings") == settings:
            log(f"[imitation] {name}: reusing its evaluation in {path}")
            return {k: (np.asarray(v) if k in ("scored", "conceded", "diff") else v) for k, v in old.items()}
    log(f"[imitation] evaluating {name} ({kind}) over {settings['trials']} trials")
    res = deploy.evaluate_team(env, eparams, module_params=module_params, **{k: v for k, v in settings.items() if k != "networks"})
    res["settings"] = settings
    os.makedirs(os.path.dirname(path), exist_ok=True)
    atomic_write_text(path, json.dumps(_jsonable(res)) + "\n")
    return res


def run_study(study: Dict, out: str, force: bool = False, log=lambda s: print(s, file=sys.stderr)) -> Dict:
    t_all = time.time()
    r = dict(study["record"])
    demos = os.path.join(out, "demos")
    manifest = rec.record(demos, force=force, log=log, **r)
    report: Dict = {
        "name": study.get("name", "imitation"),
        "record": {k: manifest[k] for k in manifest if k not in ("feature_names", "shards")},
        "configurations": {},
    }
    nets: Dict[str, tuple] = {}
    train_s = {}
    for conf in study["configurations"]:
        if conf["kind"] not in LEARNED:
            continue
        run_dir = os.path.join(out, "runs", conf["name"])
        cfg = C.from_dict(_train_dict(study, demos, conf))
        train_s[conf["name"]] = train_run(conf, cfg, run_dir, force, log)
        env, _ = ole.make_ole(demos, scope=conf["scope"], split="train", **_ole_args(study))
        nets[conf["name"]] = (conf, deploy.load_net(run_dir, conf["scope"], env.class_names))
        report["configurations"].setdefault(conf["name"], {})["held_out"] = held_out_report(demos, study, conf, run_dir)
    ev = study["eval"]
    results: Dict[str, Dict] = {}
    base = None
    for conf in study["configurations"]:
        kind = conf["kind"]
        picks = {"block1": [conf["name"]], "block2": [conf["name"]], "flat": [conf["name"]], "structured": [conf.get("block1"), conf.get("block2")]}.get(
            kind, []
        )
        net_map, params = {}, {}
        for nm in picks:
            c, (net, prm) = nets[nm]
            slot = "flat" if c["kind"] == "flat" else c["kind"]
            net_map[slot], params[slot] = net, prm
        env, eparams = deploy.deployed_env(r.get("scenario", "3v3"), kind, net_map)
        pols = [os.path.join(out, "runs", nm, "policy.msgpack") for nm in picks]
        res = evaluation(os.path.join(out, "eval", conf["name"] + ".json"), ev, env, eparams, params or None, force, log, conf["name"], kind, pols)
        results[conf["name"]] = res
        if base is None and kind == "expert":
            base = res
        summ = deploy.game_summary(res, None if res is base else base)
        summ.update(
            kind=kind,
            scope=conf.get("scope"),
            lam=conf.get("lambda"),
            ole=conf.get("ole"),
            eval_wall_s=round(res["wall_s"], 1),
            status_counts=res["status_counts"],
        )
        if conf["name"] in train_s:
            summ["train_wall_s"] = round(train_s[conf["name"]], 1)
        report["configurations"].setdefault(conf["name"], {}).update(summ)
        write_outputs(report, out)  # the tables so far (an interrupted study keeps them)
    report["findings"] = findings(report)
    report["wall_s"] = round(time.time() - t_all, 1)
    report["code_version"] = code_version()
    return report


def findings(rep: Dict) -> Dict:
    """The seed's two claims checked on these results: the delayed reward against pure imitation
    (each learned kind's best lambda != (0, 0) against its lambda = (0, 0), by goal difference), and
    the structure-preserving module against the flat one."""
    confs = rep["configurations"]
    out = {}
    for kind in LEARNED:
        pure = [n for n, c in confs.items() if c.get("kind") == kind and list(c.get("lam") or [0, 0]) == [0, 0] and c.get("scope") != "block1_full"]
        delayed = [n for n, c in confs.items() if c.get("kind") == kind and list(c.get("lam") or [0, 0]) != [0, 0]]
        if pure and delayed:
            best = max(delayed, key=lambda n: confs[n]["diff"]["mean"])
            p = confs[pure[0]]
            out[f"{kind}_delayed_vs_pure"] = {
                "pure": pure[0],
                "best_delayed": best,
                "diff_pure": p["diff"]["mean"],
                "diff_delayed": confs[best]["diff"]["mean"],
                "improves": confs[best]["diff"]["mean"] > p["diff"]["mean"],
            }
    struct = [n for n, c in confs.items() if c.get("kind") in ("structured", "block1") and "diff" in c]
    flat = [n for n, c in confs.items() if c.get("kind") == "flat" and "diff" in c]
    if struct and flat:
        s = max(struct, key=lambda n: confs[n]["diff"]["mean"])
        f = max(flat, key=lambda n: confs[n]["diff"]["mean"])
        out["structured_vs_flat"] = {"structured": s, "flat": f, "diff_structured": confs[s]["diff"]["mean"], "diff_flat": confs[f]["diff"]["mean"]}
        out["structured_vs_flat"]["structured_better"] = confs[s]["diff"]["mean"] > confs[f]["diff"]["mean"]
    return out


def markdown(rep: Dict) -> str:
    r = rep["record"]
    lines = [f"# {rep['name']}: structure-preserving imitation of the scripted defence (seed 000)", ""]
    lines.append(
        f"Recorded {r['decisions']:,} decisions of {r['trials_ended']:,} finished trials ({r['scenario']}) at {r['decisions_per_s']:,.0f} decisions/s "
        f"({60 * r['decisions_per_s'] / 1e6:.2f} M per minute; {r['compile_s']} s compiling). Block-1 shares: "
        + ", ".join(f"{k} {100 * v:.1f} %" for k, v in r["block1_shares"].items())
        + "."
    )
    lines += ["", "## Held-out per-class scores (Tables 1-2)", "", "| configuration | class | precision | recall | F1 | support |", "|---|---|---|---|---|---|"]
    for n, c in rep["configurations"].items():
        for k, m in c.get("held_out", {}).get("classes", {}).items():
            lines.append(f"| {n} | {k} | {m['precision']:.3f} | {m['recall']:.3f} | {m['f1']:.3f} | {m['support']:,} |")
    lines += ["", "## Deployed against the scripted offense (Tables 3-4)", ""]
    lines += ["| configuration | scored / game | conceded / game | difference | win / draw / loss | goals per trial (95 % CI) | MWU p (diff vs Baseline 1) |"]
    lines += ["|---|---|---|---|---|---|---|"]
    for n, c in rep["configurations"].items():
        if "diff" not in c:
            continue
        g = c["goals_per_trial"]
        p = c.get("vs_baseline", {}).get("diff", {}).get("p")
        lines.append(
            f"| {n} | {c['scored']['mean']:.2f} ± {c['scored']['se']:.2f} | {c['conceded']['mean']:.2f} ± {c['conceded']['se']:.2f} | "
            f"{c['diff']['mean']:+.2f} ± {c['diff']['se']:.2f} | {100 * c['win']:.0f} / {100 * c['draw']:.0f} / {100 * c['loss']:.0f} % | "
            f"{g['rate']:.3f} ({g['ci95'][0]:.3f}-{g['ci95'][1]:.3f}) | {'' if p is None else f'{p:.3g}'} |"
        )
    lines += ["", "## The seed's findings, here", ""]
    for k, v in rep.get("findings", {}).items():
        lines.append(f"- {k}: " + ", ".join(f"{a} = {b:.3f}" if isinstance(b, float) else f"{a} = {b}" for a, b in v.items()))
    return "\n".join(lines) + "\n"


def plot(rep: Dict, path: str) -> None:
    """Seed 000's Figure 9: held-out macro F1 against the deployed team's goal difference per game."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    lines = []
    for n, c in rep["configurations"].items():
        if "held_out" in c and "diff" in c:
            ax.errorbar(c["held_out"]["macro_f1"], c["diff"]["mean"], yerr=1.96 * c["diff"]["se"], fmt="o", capsize=3)
            ax.annotate(n, (c["held_out"]["macro_f1"], c["diff"]["mean"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
        elif "diff" in c:
            lines.append((n, c["diff"]["mean"]))
    x0 = ax.get_xlim()[0]
    for n, y in lines:  # the configurations without a network (the baselines, the structured pair)
        ax.axhline(y, ls="--", lw=0.8, color="grey")
        ax.annotate(n, (x0, y), fontsize=7, color="grey", xytext=(2, 2), textcoords="offset points")
    ax.set_xlabel("held-out macro F1")
    ax.set_ylabel("goal difference per game (captures - goals)")
    ax.set_title(rep["name"])
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_outputs(rep: Dict, out: str) -> List[str]:
    os.makedirs(out, exist_ok=True)
    paths = [os.path.join(out, "imitation.json"), os.path.join(out, "imitation.md"), os.path.join(out, "imitation.png")]
    atomic_write_text(paths[0], json.dumps(_jsonable(rep), indent=1) + "\n")
    atomic_write_text(paths[1], markdown(rep))
    plot(rep, paths[2])
    return paths
