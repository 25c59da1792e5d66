"""YAML configs -> frozen dataclasses; every error names the key path, the value and what is allowed."""

import os

import pytest

from jaxsoccer.algos import config as C
from jaxsoccer.algos import hparams as H

SMOKE = os.path.join(os.path.dirname(__file__), "..", "configs", "smoke_probe.yaml")


def test_smoke_config_loads_and_round_trips(tmp_path):
    cfg = C.load_config(SMOKE)
    assert cfg.env.scenario == "probe/obs_action" and cfg.env.overrides_dict() == {"num_agents": 2}
    assert cfg.algo.network.hidden == (32,) and cfg.algo.lr == pytest.approx(3e-3)
    hash(cfg)  # usable as a cache key
    p = tmp_path / "resolved.yaml"
    p.write_text(C.dump_yaml(cfg))
    assert C.load_config(str(p)) == cfg


def test_set_overrides_parse_yaml_scalars():
    cfg = C.load_config(
        SMOKE,
        ["algo.lr=1e-4", "algo.double=true", "algo.network.hidden=[64, 64]", "env.overrides.num_agents=1", "train.total_env_steps=1e6", "env.defense=true"],
    )
    assert cfg.algo.lr == 1e-4 and isinstance(cfg.algo.lr, float)
    assert cfg.algo.double is True and cfg.algo.network.hidden == (64, 64)
    assert cfg.env.overrides_dict()["num_agents"] == 1
    assert cfg.train.total_env_steps == 1_000_000 and isinstance(cfg.train.total_env_steps, int)
    assert cfg.env.is_defense
    assert C.loads("env: {scenario: defense_1v2}").env.is_defense
    assert not C.loads("env: {scenario: 1v1}").env.is_defense


@pytest.mark.parametrize(
    "text, sets, match",
    [
        ("algo: {lrr: 0.1}", [], r"unknown key 'algo\.lrr' \(did you mean 'lr'\?\)"),
        ("{}", ["algo.network.widths=[3]"], r"unknown key 'algo\.network\.widths'"),
        ("trian: {}", [], r"unknown key 'trian'.*allowed keys here: env, algo, train"),
        ("algo: {gamma: 1.5}", [], r"algo\.gamma: got 1\.5, allowed: a number in \[0, 1\]"),
        ("algo: {lr: -1}", [], r"algo\.lr: got -1\.0, allowed: a number > 0"),
        ("algo: {lr: fast}", [], r"algo\.lr: expected a number, got 'fast'"),
        ("train: {num_envs: 2.5}", [], r"train\.num_envs: expected an integer, got 2\.5"),
        ("train: {num_envs: 0}", [], r"train\.num_envs: got 0, allowed: an integer >= 1"),
        ("algo: {double: 1}", [], r"algo\.double: expected true or false, got 1"),
        ("algo: {name: ppo}", [], r"algo\.name: got 'ppo', allowed: one of \('dqn', 'ddpg', 'pqn', 'apg'\)"),
        ("algo: {epsilon: {schedule: cosine}}", [], r"algo\.epsilon\.schedule: got 'cosine'"),
        ("algo: {network: {hidden: [64, 0]}}", [], r"algo\.network\.hidden: got \(64, 0\)"),
        ("algo: {network: 3}", [], r"algo\.network: expected a mapping"),
        ("algo: {batch_size: 64, buffer_size: 10}", [], r"algo\.buffer_size: got 10, allowed: >= algo\.batch_size"),
        ("algo: {epsilon: {start: 0.1, end: 0.5}}", [], r"algo\.epsilon\.end: got 0\.5"),
        ("algo: {n_step: 0}", [], r"algo\.n_step: got 0, allowed: an integer >= 1"),
        ("algo: {batch_size: 8, buffer_size: 16, n_step: 20}", [], r"algo\.n_step: got 20, allowed: <= algo\.buffer_size"),
        ("algo: {advantage_learning: 1.0}", [], r"algo\.advantage_learning: got 1\.0, allowed: a number in \[0, 1\)"),
        ("algo: {name: ddpg, advantage_learning: 0.5}", [], r"algo\.advantage_learning: got 0\.5, allowed: 0 when"),
        ("algo: {policy_average: 1.5}", [], r"algo\.policy_average: got 1\.5, allowed: a number in \[0, 1\]"),
        ("algo: {name: ddpg, policy_average: 0.01}", [], r"algo\.policy_average: got 0\.01, allowed: 0 when"),
        (
            "algo: {act_with_average: true}",
            [],
            r"algo\.act_with_average: got True, allowed: false unless "
            r"algo\.policy_average > 0 \(got 0\.0\)",
        ),
        ("train: {sweep: {algo.batch_size: [32, 64]}}", [], r"key 'algo\.batch_size' cannot be swept"),
        ("train: {sweep: {algo.lr: []}}", [], r"train\.sweep\.algo\.lr: expected a non-empty list"),
        ("train: {sweep: {algo.gamma: [0.9, 2.0]}}", [], r"algo\.gamma: got 2\.0, allowed: a number in \[0, 1\]"),
        ("env: {overrides: [1, 2]}", [], r"env\.overrides: expected a mapping"),
        ("{}", ["algo.lr"], r"--set 'algo\.lr': expected key\.path=value"),
        ("algo: {lr: 0.1}", ["algo.lr.x=1"], r"'algo\.lr' is not a section"),
        ("{}", ["algo.lr.x=1"], r"algo\.lr: expected a number, got \{'x': 1\}"),
        ("algo: [1, 2", [], r"not valid YAML"),
    ],
)
def test_errors_name_key_value_and_allowed(text, sets, match):
    with pytest.raises(C.ConfigError, match=match):
        C.loads(text, sets)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(C.ConfigError, match="config file not found"):
        C.load_config(str(tmp_path / "nope.yaml"))
    with pytest.raises(C.ConfigError, match="cannot read config file"):
        C.load_config(str(tmp_path))  # a folder
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(C.ConfigError, match="cannot read config file|not valid YAML"):
        C.load_config(str(bad))
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(C.ConfigError, match="top level must be a mapping"):
        C.load_config(str(lst))


def test_sweep_grid_and_hparams():
    cfg = C.loads("train: {sweep: {algo.lr: [0.1, 0.2], algo.epsilon.end: [0.0, 0.05, 0.1]}}")
    points = C.sweep_points(cfg)
    assert len(points) == 6 and points[0] == {"algo.lr": 0.1, "algo.epsilon.end": 0.0}
    pts, hp = H.grid(cfg)
    assert pts == points and hp.lr.shape == (6,) and hp.eps_end.shape == (6,)
    assert float(hp.lr[5]) == pytest.approx(0.2) and float(hp.eps_end[5]) == pytest.approx(0.1)
    single = H.from_config(C.loads("algo: {bootstrap_on_truncation: true, max_grad_norm: null}"))
    assert float(single.bootstrap_on_truncation) == 1.0
    assert not H.clipping_enabled(C.loads("algo: {max_grad_norm: null}"))
    assert set(H.FIELD_OF) == set(C.SWEEPABLE)


def test_misspelled_env_override_is_refused_at_load_with_the_allowed_keys():
    with pytest.raises(C.ConfigError) as e:
        C.loads("env: {scenario: 1v0, overrides: {obs: high_level, frames_per_trail: 10}}")
    msg = str(e.value)
    assert "'frames_per_trail'" in msg and "did you mean 'frames_per_trial'" in msg
    assert "EnvParams fields:" in msg and "untouched_time" in msg and "PhysicsParams" in msg
    # every kind of key a built-in scenario takes passes: an EnvConfig field, an EnvParams field, a physics one
    C.loads("env: {scenario: 1v0, overrides: {obs: high_level, frames_per_trial: 10, ball_decay: 0.9}}")
    # a probe scenario's factory declares no keys: nothing is checked at load (make() checks)
    C.loads("env: {scenario: probe/one_step, overrides: {}}")
