"""Bad input, faults and misuse (issue 15): every bad value gets a named error (exit 2 without a
traceback on the CLIs), malformed actions under ``jit`` never reach the physics, and ``--force``
removes only what a run wrote."""

import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.game import actions as act
from jaxsoccer.train import remove_run_files

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
SMOKE = os.path.join(ROOT, "configs", "smoke.yaml")
SHARED = os.path.join(ROOT, "..", "shared", "conformance")


def _cli(args, **kw):
    env = dict(os.environ, JAX_PLATFORMS="cpu", JAXSOCCER_CPU_DEVICES="1")
    return subprocess.run([sys.executable, "-m"] + args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=600, **kw)


# ------------------------------------------------------------------------------------ the API

BAD_MAKE = [
    ({"frames_per_trial": "abc"}, "frames_per_trial"),
    ({"frames_per_trial": 1.5}, "frames_per_trial"),
    ({"frames_per_trial": None}, "frames_per_trial"),
    ({"frames_per_trial": 0}, "frames_per_trial"),
    ({"untouched_time": "x"}, "untouched_time"),
    ({"offense_on_ball": -3}, "offense_on_ball"),
    ({"deterministic": "yes"}, "deterministic"),
    ({"action_mask": "no"}, "action_mask"),
    ({"differentiable": 1}, "differentiable"),
    ({"ball_decay": "abc"}, "ball_decay"),
    ({"ball_decay": -5.0}, "ball_decay"),
    ({"no_such_field": 1}, "no_such_field"),
    ({"obs": "pixel"}, "obs"),
    ({"offense_npcs": 20}, "offense"),
]


@pytest.mark.parametrize("overrides,named", BAD_MAKE, ids=[next(iter(o)) + "=" + repr(next(iter(o.values()))) for o, _ in BAD_MAKE])
def test_make_names_the_bad_value(overrides, named):
    with pytest.raises(ValueError, match=named):
        jaxsoccer.make("1v0", **overrides)


def test_valid_edge_values_are_accepted():
    for kw in ({"frames_per_trial": -1}, {"untouched_time": -1}, {"offense_on_ball": 5}, {"deterministic": np.bool_(True)}):
        env, params = jaxsoccer.make("1v0", **kw)
    with pytest.raises(ValueError, match="ball_decay"):
        ph.PhysicsParams(ball_decay="0.9")


@pytest.mark.parametrize(
    "scenario,overrides,bad",
    [
        ("1v0", {"actions": "dash"}, lambda a: a.at[0, 0].set(jnp.nan)),
        pytest.param("empty_goal", {}, lambda a: (a[0], a[1].at[0, 4].set(jnp.inf)), marks=pytest.mark.slow),
        ("1v0", {}, lambda a: a.at[0].set(99)),
        pytest.param("1v0", {"actions": "any"}, lambda a: (a[0].at[0].set(-1), a[1]), marks=pytest.mark.slow),
    ],
    ids=["dash_nan", "low_level_inf", "discrete_99", "any_minus_1"],
)
def test_malformed_actions_under_jit_become_no_command(scenario, overrides, bad):
    env, params = jaxsoccer.make(scenario, **overrides)
    space = env.action_space(params)
    n, steps = 4, 24

    def run(key):
        obs, state = env.reset(key, params)

        def body(state, k):
            ka, ks = jax.random.split(k)
            a = space.sample(ka)
            a = jax.tree.map(lambda x: x, bad(a))
            obs, state, r, term, trunc, info = env.step(ks, state, a, params)
            return state, (obs, r, info["invalid_actions"], state.world.pos, state.world.ball_pos)

        return jax.lax.scan(body, state, jax.random.split(key, steps))[1]

    obs, rew, invalid, pos, ball = jax.jit(jax.vmap(run))(jax.random.split(jax.random.PRNGKey(1), n))
    assert bool(jnp.all(invalid[..., 0])), "the malformed action was not flagged"
    for x in (obs, rew, pos, ball):
        assert bool(jnp.all(jnp.isfinite(x))), "a malformed action reached the state"


def test_sanitise_passes_valid_actions_through_unchanged():
    env, params = jaxsoccer.make("2v2", actions="low_level")
    a = env.action_space(params).sample(jax.random.PRNGKey(0))
    clean, invalid = act.sanitise(env.action_spec, a)
    assert not bool(jnp.any(invalid))
    np.testing.assert_array_equal(clean[0], a[0])
    np.testing.assert_array_equal(clean[1], a[1])


# ------------------------------------------------------------------------------------ the CLIs


def test_train_refuses_abbreviated_flags_and_an_empty_out(tmp_path):
    p = _cli(["jaxsoccer.train", "--config", SMOKE, "--seed", "3", "--out", str(tmp_path / "a")])
    assert p.returncode == 2 and "--seed" in p.stderr and not (tmp_path / "a").exists()
    p = _cli(["jaxsoccer.train", "--config", SMOKE, "--out", ""])
    assert p.returncode == 2 and "--out ''" in p.stderr and "Traceback" not in p.stderr


def test_train_names_a_string_boolean_and_leaves_the_folder_usable(tmp_path):
    out = tmp_path / "run"
    p = _cli(["jaxsoccer.train", "--config", SMOKE, "--set", "env.overrides={action_mask: 'no'}", "--out", str(out), "--no-progress"])
    assert p.returncode == 2 and "action_mask" in p.stderr and "Traceback" not in p.stderr, p.stderr[-2000:]
    assert not out.exists() or not os.listdir(out)  # no config.yaml left to block the corrected rerun


def test_train_out_under_a_file_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    p = _cli(["jaxsoccer.train", "--config", SMOKE, "--out", str(f / "run")])
    assert p.returncode == 2 and "output folder" in p.stderr and "Traceback" not in p.stderr


def test_force_removes_only_what_a_run_wrote(tmp_path):
    out = tmp_path / "run"
    (out / "checkpoints").mkdir(parents=True)
    (out / "tensorboard" / "p0_s0").mkdir(parents=True)
    for name in ("config.yaml", "metrics.csv", "checkpoints/latest.msgpack", "checkpoints/.tmp-x-latest.msgpack", "tensorboard/p0_s0/ev"):
        (out / name).write_text("run")
    (out / "checkpoints" / "mine.txt").write_text("the user's")
    (out / "notes.md").write_text("the user's")
    remove_run_files(str(out))
    left = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    assert left == ["checkpoints", "checkpoints/mine.txt", "notes.md"]


def test_viz_refuses_bad_numbers_and_a_folder_as_out(tmp_path):
    for args in (["--fps", "inf"], ["--scale", "1e9"], ["--hold", "-1"], ["--episodes", "0"]):
        p = _cli(["jaxsoccer.viz", "--scenario", "1v0", "--out", str(tmp_path / "a.gif")] + args)
        assert p.returncode == 2 and args[0] in p.stderr and "Traceback" not in p.stderr, (args, p.stderr[-500:])
    (tmp_path / "d.gif").mkdir()
    p = _cli(["jaxsoccer.viz", "--scenario", "1v0", "--out", str(tmp_path / "d.gif")])
    assert p.returncode == 2 and "folder" in p.stderr


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="the shared conformance cases are not beside the repository")
def test_conformance_json_report_of_a_failing_case(tmp_path):
    with open(os.path.join(SHARED, "a_dash100_x20_then_idle10.json")) as f:
        case = json.load(f)
    case["frames"][5]["player"]["x"] += 0.5  # a recording the physics cannot reproduce
    bad = tmp_path / "bad_case.json"
    bad.write_text(json.dumps(case))
    report = tmp_path / "missing" / "folder" / "report.json"
    p = _cli(["jaxsoccer.conformance", str(bad), "--json", str(report)])
    assert p.returncode == 1 and "FAIL" in p.stdout and "Traceback" not in p.stderr, p.stderr[-2000:]
    data = json.loads(report.read_text())
    assert data["trajectories"][0]["passed"] is False
    p = _cli(["jaxsoccer.conformance", str(bad), "--json", str(tmp_path)])
    assert p.returncode == 2 and "folder" in p.stderr


# ------------------------------------------------------------------------------ config and runs


@pytest.mark.parametrize(
    "sets,named",
    [
        (["algo.learning_starts=8000"], "algo.learning_starts"),
        (["algo.buffer_size=8"], "algo.buffer_size"),
        (["algo.epsilon.end=1.5"], "algo.epsilon.end"),
        (["train.num_envs='16'"], "train.num_envs"),
        (["train.chunk_env_steps=9000"], "train.chunk_env_steps"),
    ],
)
def test_config_cross_field_rules(sets, named):
    from jaxsoccer.algos import config as C

    with pytest.raises(C.ConfigError, match=named.replace(".", r"\.")):
        C.load_config(SMOKE, sets)


def test_duplicate_yaml_keys_are_an_error(tmp_path):
    from jaxsoccer.algos import config as C

    text = open(SMOKE).read() + "\ntrain:\n  seeds: 2\n"
    with pytest.raises(C.ConfigError, match="duplicate key 'train'"):
        C.loads(text)


def test_evaluate_names_a_policy_json_without_config(tmp_path):
    (tmp_path / "policy.json").write_text(json.dumps({"grid_points": [{}]}))
    (tmp_path / "policy.msgpack").write_bytes(b"")
    p = _cli(["jaxsoccer.evaluate", "--run", str(tmp_path)])
    assert p.returncode == 2 and "config" in p.stderr and "Traceback" not in p.stderr, p.stderr[-1000:]


def test_gymnasium_env_refuses_to_step_after_close():
    import gymnasium

    env = gymnasium.make("jaxsoccer/HFO-1v0-v0")
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(env.action_space.sample())


def test_resume_never_loses_history_nor_takes_a_foreign_or_overrun_checkpoint(tmp_path):
    from jaxsoccer import train

    probe = os.path.join(ROOT, "configs", "smoke_probe.yaml")
    out = str(tmp_path / "run")
    base = ["--config", probe, "--no-progress", "--out", out]
    assert train.main(base + ["--set", "train.total_env_steps=1600"]) == 0  # two chunks of 800
    metrics = os.path.join(out, "metrics.csv")
    lines = open(metrics).read().splitlines()
    open(metrics, "w").write("\n".join(lines[:3]) + "\n")  # header + chunk 0 (2 seeds): chunk 1 lost
    assert train.main(base + ["--resume"]) == 2  # refused: the history would lose chunk 1
    open(metrics, "w").write("\n".join(lines) + "\n")
    assert train.main(base + ["--resume", "--set", "train.total_env_steps=800"]) == 2  # checkpoint past the budget
    card = os.path.join(out, "checkpoints", "latest.json")
    info = json.load(open(card))
    json.dump(dict(info, config_key="0" * 16), open(card, "w"))
    assert train.main(base + ["--resume"]) == 2  # a checkpoint of another config
    json.dump(info, open(card, "w"))
    stale = os.path.join(out, "checkpoints", ".tmp-abc123-latest.msgpack")  # a write killed midway
    open(stale, "wb").write(b"half a checkpoint")
    mine = os.path.join(out, "checkpoints", "my_notes.txt")
    open(mine, "w").write("keep me")
    assert train.main(base + ["--resume"]) == 0
    assert not os.path.exists(stale) and open(mine).read() == "keep me"
    chunks = [int(r.split(",")[2]) for r in open(metrics).read().splitlines()[1:]]
    assert chunks == [0, 0, 1, 1, 2, 2]


@pytest.mark.slow
def test_evaluate_refuses_a_report_without_finished_episodes(tmp_path):
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos.loop import make_train
    from jaxsoccer.evaluate import policy_template
    from jaxsoccer.util import checkpoint

    cfg = C.load_config(SMOKE, ["train.eval_max_steps=1", "train.eval_episodes=4"])
    trainer = make_train(cfg)
    points, _ = trainer.grid()
    checkpoint.save(str(tmp_path / "policy.msgpack"), policy_template(trainer, len(points), cfg.train.seeds))
    meta = {"format": "jaxsoccer-policy-1", "learner": "dqn", "config": C.to_dict(cfg), "grid_points": points, "seeds": cfg.train.seeds}
    (tmp_path / "policy.json").write_text(json.dumps(meta))
    p = _cli(["jaxsoccer.evaluate", "--run", str(tmp_path)])
    assert p.returncode == 2 and "eval_max_steps" in p.stderr and "Traceback" not in p.stderr, p.stderr[-1000:]
    assert not (tmp_path / "eval.json").exists()
    p = _cli(["benchmarks.run", "--quick", "--only", "profile"])
    assert p.returncode == 2 and "no --quick form" in p.stderr


@pytest.mark.parametrize(
    "build,named",
    [
        (lambda: ph.new_world(2, side=[1]), "side"),
        (lambda: ph.new_world(2, side=[1, 5]), "side"),
        (lambda: ph.Commands.make([99, 0]), "kind"),
        (lambda: ph.Commands.make([ph.DASH], power=float("nan")), "power"),
        (lambda: ph.Commands.make([ph.TURN], angle=float("inf")), "angle"),
    ],
    ids=["side_shape", "side_value", "kind_99", "power_nan", "angle_inf"],
)
def test_physics_constructors_name_bad_values(build, named):
    with pytest.raises(ValueError, match=named):
        build()


def test_physics_step_turns_malformed_commands_into_none_and_flags_them():
    w = ph.new_world(3)
    nan, inf = float("nan"), float("inf")
    c = ph.Commands.none(3).replace(kind=jnp.array([ph.DASH, 99, ph.KICK], jnp.int32), power=jnp.array([nan, 10.0, 50.0]), angle=jnp.array([0.0, 0.0, inf]))
    clean, invalid = ph.sanitise_commands(c)
    np.testing.assert_array_equal(invalid, [True, True, True])
    assert bool(jnp.all(clean.kind == ph.NONE))
    w2 = jax.jit(ph.step)(w, c, ph.PhysicsParams(), jax.random.PRNGKey(0))
    for x in jax.tree.leaves(w2):
        if jnp.issubdtype(x.dtype, jnp.floating):
            assert bool(jnp.all(jnp.isfinite(x)))
    np.testing.assert_array_equal(w2.pos, ph.step(w, ph.Commands.none(3), ph.PhysicsParams(), jax.random.PRNGKey(0)).pos)
    ok = ph.Commands.make(jnp.array([ph.DASH, ph.TURN, ph.NONE]), power=jnp.array([50.0, 0.0, 0.0]), angle=jnp.array([10.0, 30.0, 0.0]))
    same, flags = ph.sanitise_commands(ok)
    assert not bool(jnp.any(flags)) and all(bool(jnp.all(a == b)) for a, b in zip(jax.tree.leaves(same), jax.tree.leaves(ok)))


def test_check_actions_raises_through_checkify_instead_of_dropping():
    from jax.experimental import checkify

    env, params = jaxsoccer.make("1v0", actions="dash", check_actions=True)
    key = jax.random.PRNGKey(0)
    _, state = env.reset(key, params)
    step = checkify.checkify(jax.jit(env.step), errors=checkify.user_checks)
    err, _ = step(key, state, jnp.array([[50.0, 0.0]]), params)
    err.throw()  # a valid action passes
    err, _ = step(key, state, jnp.array([[jnp.nan, 0.0]]), params)
    with pytest.raises(Exception, match="malformed action"):
        err.throw()


def test_requests_that_cannot_fit_in_memory_are_refused_up_front(tmp_path, capsys):
    from jaxsoccer import train

    out = str(tmp_path / "big")
    probe = os.path.join(ROOT, "configs", "smoke_probe.yaml")
    assert train.main(["--config", probe, "--no-progress", "--out", out, "--set", "algo.buffer_size=2000000000"]) == 2
    err = capsys.readouterr().err
    assert "GiB" in err and "algo.buffer_size" in err and "Traceback" not in err
    assert not os.path.exists(os.path.join(out, "config.yaml"))  # the corrected command may use the same --out


def test_evaluation_memory_estimate_names_the_episodes(monkeypatch):
    from jaxsoccer import evaluate
    from jaxsoccer.algos import config as C

    trainer = jaxsoccer.train.make_train(C.load_config(os.path.join(ROOT, "configs", "smoke_probe.yaml")))
    evaluate._check_eval_memory(trainer, 1000, 1000)  # fits this machine
    monkeypatch.setattr(evaluate, "machine_memory_bytes", lambda: 1000)
    with pytest.raises(ValueError, match="1,000 episodes.*--episodes"):
        evaluate._check_eval_memory(trainer, 1000, 1000)
