"""Seed 000's study pieces: the per-class scores, the game statistics, the class maps of the
deployed networks, the study config checks and the report; end to end (slow) on a tiny study."""

import copy
import json
import os

import numpy as np
import pytest
import yaml
from scipy import stats

from jaxsoccer.behaviours import defence_module as dm
from jaxsoccer.imitation import deploy
from jaxsoccer.imitation import study as S

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "configs", "imitation_3v3.yaml")


def test_class_report_by_hand():
    labels = np.array([0, 0, 0, 1, 1, 2])
    preds = np.array([0, 0, 1, 1, 2, 2])
    r = deploy.class_report(labels, preds, ("a", "b", "c"))
    # a: tp 2, predicted 2, true 3; b: tp 1, predicted 2, true 2; c: tp 1, predicted 2, true 1
    assert r["classes"]["a"] == pytest.approx({"precision": 1.0, "recall": 2 / 3, "f1": 0.8, "support": 3})
    assert r["classes"]["b"]["precision"] == pytest.approx(0.5) and r["classes"]["b"]["recall"] == pytest.approx(0.5)
    assert r["classes"]["c"]["f1"] == pytest.approx(2 * 0.5 * 1.0 / 1.5)
    assert r["accuracy"] == pytest.approx(4 / 6)
    assert r["confusion"] == [[2, 1, 0], [0, 1, 1], [0, 0, 1]]


def test_game_summary_against_scipy():
    rng = np.random.default_rng(0)
    mk = lambda lam_s, lam_c: {"scored": rng.poisson(lam_s, 200), "conceded": rng.poisson(lam_c, 200)}
    a, b = mk(6, 8), mk(7, 6)
    for r in (a, b):
        r["diff"] = r["scored"] - r["conceded"]
        r["trials"], r["games"] = 4000, 200
    s = deploy.game_summary(a, b)
    want = stats.mannwhitneyu(a["diff"], b["diff"], alternative="two-sided")
    assert s["vs_baseline"]["diff"]["p"] == pytest.approx(want.pvalue)
    assert s["diff"]["mean"] == pytest.approx(a["diff"].mean())
    assert s["diff"]["se"] == pytest.approx(a["diff"].std(ddof=1) / np.sqrt(200))
    assert s["win"] + s["draw"] + s["loss"] == pytest.approx(1.0)
    assert s["goals_per_trial"]["rate"] == pytest.approx(a["conceded"].sum() / 4000)
    lo, hi = s["goals_per_trial"]["ci95"]
    assert lo < s["goals_per_trial"]["rate"] < hi


def test_class_maps_of_the_scopes():
    b1, b2 = deploy.class_decisions("block1_reduced", ("intercept", "handover"))
    assert b1.tolist() == [dm.INTERCEPT, dm.HANDOVER] and b2.tolist() == [-1, -1]
    b1, b2 = deploy.class_decisions("block2", ("PRESS", "OTHER"))
    assert b1.tolist() == [dm.HANDOVER] * 2 and b2.tolist() == [dm.PRESS, dm.OTHER]
    b1, b2 = deploy.class_decisions("flat", dm.FLAT)
    assert b1.tolist() == [0, 1, 2, 3, dm.HANDOVER, dm.HANDOVER] and b2.tolist() == [-1, -1, -1, -1, dm.PRESS, dm.OTHER]
    with pytest.raises(ValueError, match="kind 'nope'"):
        deploy.module_hook("nope", {})
    with pytest.raises(ValueError, match="needs the network"):
        deploy.module_hook("structured", {})


def test_shipped_study_config_loads():
    s = S.load_study(CONFIG)
    kinds = {c["kind"] for c in s["configurations"]}
    assert set(deploy.KINDS) <= kinds


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda s: s["configurations"].append({"name": "baseline1", "kind": "expert"}), "appears twice"),
        (lambda s: s["configurations"].append({"name": "x", "kind": "block2", "scope": "flat"}), "needs scope"),
        (lambda s: s["configurations"].append({"name": "x", "kind": "flat", "scope": "flat", "lambda": [-1, 0]}), "lambda must be"),
        (lambda s: s["configurations"].append({"name": "x", "kind": "structured", "block1": "flat", "block2": "block2"}), "block1 must name"),
        (lambda s: s.update(extra=1), "allowed"),
        (lambda s: s["learner"]["algo"].update(gamma=2.0), "gamma"),
    ],
)
def test_bad_study_configs_are_refused(tmp_path, edit, match):
    with open(CONFIG) as f:
        s = yaml.safe_load(f)
    edit(s)
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(s))
    with pytest.raises(Exception, match=match):
        S.load_study(str(p))


def _fake_report():
    conf = {}
    for name, kind, lam, diff in [("b1", "expert", None, 0.5), ("r0", "block1", [0, 0], -1.0), ("r5", "block1", [0.5, 0], 0.2), ("f", "flat", [0, 0], -2.0)]:
        c = {"kind": kind, "lam": lam, "scope": None if kind == "expert" else ("flat" if kind == "flat" else "block1_reduced")}
        c.update({k: {"mean": diff if k == "diff" else 1.0, "se": 0.1} for k in ("scored", "conceded", "diff")})
        c.update(win=0.5, draw=0.2, loss=0.3, goals_per_trial={"rate": 0.3, "ci95": [0.28, 0.32]})
        if kind != "expert":
            c["held_out"] = {"macro_f1": 0.8, "classes": {"intercept": {"precision": 0.9, "recall": 0.8, "f1": 0.85, "support": 10}}}
        conf[name] = c
    rec = {"decisions": 10, "trials_ended": 2, "scenario": "3v3", "decisions_per_s": 100.0, "compile_s": 1.0, "block1_shares": {"position": 0.1}}
    return {"name": "t", "record": rec, "configurations": conf}


def test_findings_and_outputs(tmp_path):
    rep = _fake_report()
    f = S.findings(rep)
    assert f["block1_delayed_vs_pure"]["improves"] and f["block1_delayed_vs_pure"]["best_delayed"] == "r5"
    assert f["structured_vs_flat"]["structured_better"]
    rep["findings"] = f
    paths = S.write_outputs(rep, str(tmp_path))
    assert all(os.path.getsize(p) > 0 for p in paths)
    md = open(paths[1]).read()
    assert "| r5 | 1.00 ± 0.10 | 1.00 ± 0.10 | +0.20 ± 0.10 |" in md
    assert json.load(open(paths[0]))["name"] == "t"


@pytest.mark.slow
def test_tiny_study_end_to_end(tmp_path):
    """record -> train -> deploy -> evaluate on a study small enough for minutes; then the second
    run reuses every complete stage."""
    with open(CONFIG) as f:
        s = yaml.safe_load(f)
    s["record"].update(decisions=20000, num_envs=64, cycles=100)
    s["learner"]["train"].update(total_env_steps=20480, chunk_env_steps=10240, num_envs=64, eval_episodes=64)
    s["learner"]["algo"].update(learning_starts=1000, buffer_size=20000)
    s["learner"]["algo"]["epsilon"]["steps"] = 10000
    s["configurations"] = [c for c in s["configurations"] if c["name"] in ("baseline1", "baseline2", "block1_reduced", "block2", "structured")]
    s["eval"].update(trials=40, game_trials=20, num_envs=2)
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(s))
    study = S.load_study(str(p))
    out = str(tmp_path / "out")
    rep = S.run_study(study, out)
    for name in ("baseline1", "baseline2", "block1_reduced", "block2", "structured"):
        c = rep["configurations"][name]
        assert c["trials"] == 40 and c["games"] == 2
    assert "held_out" in rep["configurations"]["block1_reduced"]
    assert rep["record"]["decisions"] >= 20000
    logs = []
    rep2 = S.run_study(copy.deepcopy(study), out, log=logs.append)
    assert any("reusing the complete run" in m for m in logs)
    assert rep2["configurations"]["baseline1"]["diff"] == rep["configurations"]["baseline1"]["diff"]


def test_recorder_refuses_bad_settings(tmp_path):
    from jaxsoccer.imitation import record as rec

    with pytest.raises(ValueError, match="decisions = 0"):
        rec.record(str(tmp_path), decisions=0)
    with pytest.raises(ValueError, match="needs >= 2"):
        rec.recording_env("1v1")
    env, _ = rec.recording_env("4v5")
    assert env.num_agents == 0 and rec.field_defenders(env.layout) == [s for s in env.layout.defense_slots if not env.layout.goalie[s]]
    (tmp_path / "manifest.json").write_text(json.dumps({"settings": {"scenario": "3v3"}}))
    with pytest.raises(ValueError, match="holds a different recording"):
        rec.record(str(tmp_path), decisions=10)
