"""The skill study command (issue 20): its config is validated, the scripted baseline plays the
same starts as the learners, the fixed starts are placed as written, and the outputs are complete."""

from __future__ import annotations

import json
import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")

import jax
import numpy as np
import pytest

from jaxsoccer import skills_study as S
from jaxsoccer.game.state import GOAL

SCRIPTED = "scripted: {name: scripted, scenario: skill_go_to_ball, overrides: {actions: high_level}, action: Go_To_Ball}\n"
STARTS = """fixed_starts:
  - {name: ahead, player: [10.0, 0.0], body: 0.0, ball: [30.0, 0.0]}
  - {name: behind, player: [30.0, 0.0], body: 0.0, ball: [10.0, 0.0]}
"""


def _write(tmp_path, text, name="study.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


# slow (~1.1 min: a whole study run); the study's start placement and config tests stay
@pytest.mark.slow
def test_scripted_go_to_ball_study_from_fixed_and_random_starts(tmp_path):
    path = _write(tmp_path, "name: t\nruns: []\n" + SCRIPTED + "eval: {episodes: 8, max_steps: 120, seed: 3, fixed_trials: 8}\n" + STARTS)
    rep = S.run_study(S.load_study(path), str(tmp_path / "out"), log=lambda s: None)
    fixed = rep["results"]["fixed_starts"]["scripted"]
    # 20 m straight ahead at up to ~1 m/cycle: 19+ cycles; turning round first costs a few more
    assert fixed["ahead"]["successes"] == 8 and 19 <= fixed["ahead"]["mean_cycles_to_success"] <= 35
    assert fixed["behind"]["successes"] == 8 and fixed["behind"]["mean_cycles_to_success"] > fixed["ahead"]["mean_cycles_to_success"]
    rnd = rep["results"]["random_starts"]["scripted"]
    assert rnd["trials"] == 8 and rnd["success_rate"] > 0.5
    for f in ("skills.json", "skills.md", "skills.png"):
        assert os.path.getsize(tmp_path / "out" / f) > 0
    assert json.load(open(tmp_path / "out" / "skills.json"))["results"] == json.loads(json.dumps(rep["results"]))
    assert "| scripted |" in open(tmp_path / "out" / "skills.md").read()


def test_fixed_start_places_player_body_and_ball():
    env, params, _ = S.scripted_method({"scenario": "skill_go_to_ball", "overrides": {"actions": "high_level"}, "action": "Go_To_Ball"})
    obs, st, keys = S.fixed_starts(env, params, {"player": [20.0, -10.0], "body": 90.0, "ball": [20.0, 5.0]}, 3, 0)
    assert np.allclose(np.asarray(st.world.pos[:, 0]), [20.0, -10.0]) and np.allclose(np.asarray(st.world.ball_pos), [20.0, 5.0])
    # the ball straight ahead of a body facing +y, 15 m away (eq. 3.5: sin, cos of its angle, distance)
    assert np.allclose(np.asarray(obs[:, 0, :3]), [0.0, 1.0, 15.0], atol=1e-4)
    assert keys.shape[0] == 3


@pytest.mark.slow
def test_play_first_episodes_reports_the_first_trial_only():
    env, params, policy = S.scripted_method({"scenario": "skill_go_to_ball", "overrides": {"actions": "high_level"}, "action": "Go_To_Ball"})
    obs, st, keys = S.random_starts(env, params, 8, 1)
    status, length = S.play_first_episodes(env, params, policy, obs, st, keys, 330)
    assert ((status == GOAL) | (status > 1)).all() and (length >= 1).all() and (length <= 330).all()
    # too few cycles to arrive: no trial has ended yet (status 0)
    status0, _ = S.play_first_episodes(env, params, policy, obs, st, keys, 1)
    assert (status0 == 0).all()
    assert jax.tree_util.tree_leaves(st)[0].shape[0] == 8


@pytest.mark.parametrize(
    "text, needle",
    [
        ("name: t\nrunz: []\n", "unknown key"),
        ("runs: [{name: a, config: nowhere.yaml}]\n", "no config file"),
        ("eval: {episodes: 0}\n", "eval.episodes"),
        ("scripted: {scenario: skill_go_to_ball}\n", "scripted must be"),
        ("fixed_starts: [{name: a, player: [0, 0]}]\n", "each fixed start"),
    ],
)
def test_bad_study_configs_are_refused(tmp_path, text, needle):
    with pytest.raises(ValueError, match=needle):
        S.load_study(_write(tmp_path, text))


def test_unknown_scripted_action_names_the_allowed_ones():
    with pytest.raises(ValueError, match="Go_To_Ball"):
        S.scripted_method({"scenario": "skill_go_to_ball", "overrides": {"actions": "high_level"}, "action": "GO_TO_BALL"})


@pytest.mark.slow
def test_study_trains_its_runs_and_reuses_them(tmp_path):
    cfg = _write(
        tmp_path,
        open(os.path.join(os.path.dirname(__file__), "..", "configs", "skill_go_to_ball_apg.yaml")).read(),
        "apg.yaml",
    )
    text = open(cfg).read().replace("total_env_steps: 300000", "total_env_steps: 16384").replace("chunk_env_steps: 32768", "chunk_env_steps: 8192")
    text = text.replace("eval_episodes: 1000", "eval_episodes: 8")
    open(cfg, "w").write(text)
    path = _write(tmp_path, f"name: t\nruns: [{{name: apg, config: {cfg}}}]\n" + SCRIPTED + "eval: {episodes: 8, max_steps: 60, fixed_trials: 2}\n")
    logs = []
    rep = S.run_study(S.load_study(path), str(tmp_path / "out"), log=logs.append)
    assert set(rep["results"]["random_starts"]) == {"apg", "scripted"}
    assert rep["trained"]["apg"]["env_steps_per_seed"] == 16384 and "wall_time_s" in rep["curves"]["apg"][-1]
    S.run_study(S.load_study(path), str(tmp_path / "out"), log=logs.append)
    assert any("reusing the complete run" in s for s in logs)


def test_results_file_keeps_every_study(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "skills.png").write_bytes(b"png")
    empty = {"random_starts": {}, "fixed_starts": {}, "common_starts": {"starts": 0, "mean_cycles": {}}}
    res = str(tmp_path / "results" / "skills.json")
    os.makedirs(os.path.dirname(res))
    for name in ("a", "b", "a"):
        S.store_results(
            res, {"study": name, "eval": {"episodes": 1, "fixed_trials": 1}, "results": empty, "trained": {}, "fixed_starts": [], "tag": name}, str(out)
        )
    stored = json.load(open(res))
    assert sorted(stored) == ["a", "b"] and stored["a"]["tag"] == "a"
    assert (tmp_path / "results" / "a.md").read_text().startswith("### a") and (tmp_path / "results" / "b.png").read_bytes() == b"png"


def test_shipped_study_configs_load_and_name_existing_runs():
    """configs/studies/*.yaml are study configs (not training configs); each validates and its
    runs' training configs load."""
    import glob

    from jaxsoccer.algos.config import load_config

    here = os.path.join(os.path.dirname(__file__), "..")
    paths = sorted(glob.glob(os.path.join(here, "configs", "studies", "*.yaml")))
    assert len(paths) >= 2
    cwd = os.getcwd()
    os.chdir(here)  # run paths are relative to the repository root
    try:
        for p in paths:
            study = S.load_study(p)
            assert study["runs"] and study["scripted"] and len(study["fixed_starts"]) == 4
            for r in study["runs"]:
                load_config(r["config"])
    finally:
        os.chdir(cwd)
