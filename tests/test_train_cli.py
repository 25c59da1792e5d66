"""The training and evaluation CLIs, end to end on a probe MDP with a tiny budget."""

import json
import os
import subprocess
import sys

import pytest
import yaml

from jaxsoccer.algos import config as C

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SMOKE = os.path.join(ROOT, "configs", "smoke_probe.yaml")
os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite


@pytest.fixture(scope="module")
def cli_env(tmp_path_factory):
    env = dict(os.environ)
    env.setdefault("JAX_COMPILATION_CACHE_DIR", str(tmp_path_factory.mktemp("jax_cache")))
    env.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
    env["JAX_PLATFORMS"] = "cpu"
    return env


def _run(args, env, cwd=ROOT):
    return subprocess.run([sys.executable, "-m"] + args, env=env, cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory, cli_env):
    out = str(tmp_path_factory.mktemp("runs") / "smoke")
    p = _run(["jaxsoccer.train", "--config", SMOKE, "--out", out, "--no-progress"], cli_env)
    assert p.returncode == 0, p.stderr
    return out, p


def test_smoke_run_writes_every_artifact(smoke_run):
    out, p = smoke_run
    names = set(os.listdir(out))
    assert {"config.yaml", "metrics.csv", "checkpoints", "policy.msgpack", "policy.json", "eval.json", "learning_curve.png", "run.json"} <= names
    assert not [n for n in names if n.startswith(".tmp")]  # atomic writes leave no temp files
    cfg = C.load_config(SMOKE)
    assert C.load_config(os.path.join(out, "config.yaml")) == cfg  # the resolved config
    ev = json.load(open(os.path.join(out, "eval.json")))
    assert ev["episodes"] >= cfg.train.eval_episodes
    assert 0.0 <= ev["goal_rate_ci95"][0] <= ev["goal_rate"] <= ev["goal_rate_ci95"][1] <= 1.0
    assert sum(ev["status_counts"].values()) == ev["episodes"]
    assert ev["goal_rate"] > 0.9  # the probe is learned greedily in 2,400 steps
    assert len(ev["players"]) == 2 and {"goals", "passes", "assists"} <= set(ev["players"][0])
    assert "defense_success_rate" not in ev
    rows = open(os.path.join(out, "metrics.csv")).read().strip().splitlines()
    header = rows[0].split(",")
    assert {"goal_rate", "episode_return", "loss", "q_mean", "epsilon", "env_steps", "status_GOAL"} <= set(header)
    assert len(rows) - 1 == 3 * cfg.train.seeds  # 3 chunks x 2 seeds
    assert open(os.path.join(out, "learning_curve.png"), "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    run = json.load(open(os.path.join(out, "run.json")))
    assert run["status"] == "complete" and run["num_chunks"] == 3
    # compile apart from the steady rate: the first chunk's call holds the compile
    assert 0 < run["compile_s"] <= run["first_chunk_s"] + run["eval_s"] + 1.0
    assert run["steady_env_steps_per_s"] > run["env_steps_per_s"] > 0
    assert run["jaxsoccer_version"] and "git_commit" in run
    meta = json.load(open(os.path.join(out, "policy.json")))
    assert C.from_dict(meta["config"]) == cfg and meta["leading_axes"] == ["grid_point", "seed"]
    assert meta["env_steps_per_seed"] == 3 * 800
    # what the evaluation was: of which parameters, after how much training, by which settings
    assert ev["env_steps_trained_per_seed"] == meta["env_steps_per_seed"]
    assert ev["evaluated_parameters"] == "the Q-network's final online parameters"
    assert ev["evaluation"]["max_steps"] == cfg.train.eval_max_steps and ev["evaluation"]["epsilon"] == 0.0
    assert ev["evaluation"]["envs_per_seed"] * cfg.train.seeds == ev["episodes"]
    assert ev["per_seed_goal_rate_range"] == [min(ev["per_seed_goal_rate"]), max(ev["per_seed_goal_rate"])]
    assert ev["jaxsoccer_version"] == run["jaxsoccer_version"] and ev["eval_compile_s"] >= 0
    assert "goal_rate" in p.stderr


def test_refuses_non_empty_out_dir_without_traceback(smoke_run, cli_env):
    out, _ = smoke_run
    before = os.path.getmtime(os.path.join(out, "eval.json"))
    p = _run(["jaxsoccer.train", "--config", SMOKE, "--out", out, "--set", "algo.lr=0.01"], cli_env)
    assert p.returncode == 2 and "not empty" in p.stderr and "different run" in p.stderr
    assert "Traceback" not in p.stderr
    assert os.path.getmtime(os.path.join(out, "eval.json")) == before


def test_config_errors_are_clean(tmp_path, cli_env):
    p = _run(["jaxsoccer.train", "--config", str(tmp_path / "missing.yaml")], cli_env)
    assert p.returncode == 2 and "config file not found" in p.stderr and "Traceback" not in p.stderr
    p = _run(["jaxsoccer.train", "--config", SMOKE, "--set", "algo.gamma=7", "--out", str(tmp_path / "o")], cli_env)
    assert p.returncode == 2 and "algo.gamma: got 7.0" in p.stderr and "Traceback" not in p.stderr
    p = _run(["jaxsoccer.train", "--config", SMOKE, "--set", "env.scenario=probe/nope", "--out", str(tmp_path / "o2")], cli_env)
    assert p.returncode == 2 and "unknown scenario 'probe/nope'" in p.stderr and "Traceback" not in p.stderr
    p = _run(["jaxsoccer.evaluate", "--run", str(tmp_path)], cli_env)
    assert p.returncode == 2 and "holds no saved policy" in p.stderr and "Traceback" not in p.stderr


def test_evaluate_cli_reevaluates_saved_policy(smoke_run, cli_env, tmp_path):
    out, _ = smoke_run
    report = str(tmp_path / "re.json")
    p = _run(["jaxsoccer.evaluate", "--run", out, "--episodes", "200", "--output", report], cli_env)
    assert p.returncode == 0, p.stderr
    ev = json.loads(p.stdout)
    assert ev == json.load(open(report))
    assert ev["episodes"] >= 200 and ev["goal_rate"] > 0.9
    assert {"goal_rate", "goal_rate_ci95", "episodes", "status_counts"} <= set(ev)
    assert ev["eval_epsilon"] == 0.0
    # epsilon-greedy evaluation: with epsilon 1 every action is a uniformly random legal one
    p = _run(["jaxsoccer.evaluate", "--run", out, "--episodes", "200", "--epsilon", "1", "--output", str(tmp_path / "rand.json")], cli_env)
    assert p.returncode == 0, p.stderr
    rand = json.loads(p.stdout)
    assert rand["eval_epsilon"] == 1.0 and "epsilon-greedy, epsilon 1" in p.stderr
    assert rand["goal_rate"] < ev["goal_rate"] - 0.1
    p = _run(["jaxsoccer.evaluate", "--run", out, "--epsilon", "1.5"], cli_env)
    assert p.returncode == 2 and "epsilon must be in [0, 1], got 1.5" in p.stderr


def test_resume_force_and_defense_report_in_process(tmp_path):
    from jaxsoccer import train

    full, part = str(tmp_path / "full"), str(tmp_path / "part")
    base = ["--config", SMOKE, "--no-progress"]
    assert train.main(base + ["--out", full]) == 0
    # interrupted run: one chunk, then resumed to the full budget
    assert train.main(base + ["--out", part, "--set", "train.total_env_steps=800"]) == 0
    assert train.main(base + ["--out", part, "--resume", "--set", "algo.lr=0.01"]) == 2  # config differs
    first_s = json.load(open(os.path.join(part, "run.json")))["wall_time_total_s"]
    assert train.main(base + ["--out", part, "--resume"]) == 0
    info = json.load(open(os.path.join(part, "run.json")))
    assert info["wall_time_total_s"] == pytest.approx(first_s + info["wall_time_s"], abs=0.05)  # both sessions
    a = open(os.path.join(full, "policy.msgpack"), "rb").read()
    b = open(os.path.join(part, "policy.msgpack"), "rb").read()
    assert a == b  # bit-identical final parameters
    ma = open(os.path.join(full, "metrics.csv")).read().splitlines()
    mb = open(os.path.join(part, "metrics.csv")).read().splitlines()
    drop_wall = lambda rows: [",".join(c for i, c in enumerate(r.split(",")) if i != 3) for r in rows]
    assert drop_wall(ma) == drop_wall(mb)
    # --resume with nothing to resume, --force overwrites
    assert train.main(base + ["--out", str(tmp_path / "empty"), "--resume"]) == 2
    assert train.main(base + ["--out", full, "--force", "--set", "env.defense=true"]) == 0
    ev = json.load(open(os.path.join(full, "eval.json")))
    assert ev["defense_success_rate"] == pytest.approx(1.0 - ev["goal_rate"])
    lo, hi = ev["defense_success_rate_ci95"]
    assert lo <= ev["defense_success_rate"] <= hi
    assert yaml.safe_load(open(os.path.join(full, "config.yaml")))["env"]["defense"] is True


def test_previous_wall_time_reads_the_total_or_a_completed_session(tmp_path):
    from jaxsoccer.train import _previous_wall_time

    assert _previous_wall_time(str(tmp_path)) == 0.0  # no run.json
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"status": "running", "chunk": 3, "wall_time_total_s": 12.5}))
    assert _previous_wall_time(str(tmp_path)) == 12.5
    path.write_text(json.dumps({"status": "complete", "wall_time_s": 7.0}))  # written before the total existed
    assert _previous_wall_time(str(tmp_path)) == 7.0
    path.write_text(json.dumps({"status": "running", "chunk": 0}))
    assert _previous_wall_time(str(tmp_path)) == 0.0
