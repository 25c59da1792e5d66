"""The scripts in examples/ run with tiny budgets and give meaningful answers."""

import importlib.util
import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def _load(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", os.path.join(ROOT, "examples", f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_kick_to_target_gradient_matches_the_analytic_kick(capsys):
    """jax.grad through physics.rollout(differentiable=True) finds the closed-form kick."""
    out = _load("kick_to_target").main(["--target", "20.5", "4", "--ball-rel", "0.4", "0.3", "--steps", "60"])
    assert out["miss"] < 1e-3  # metres
    assert abs(out["power_error"]) < 1e-3 * out["analytic_power"]
    assert abs(out["direction_error"]) < 1e-2  # degrees
    assert 0 < out["analytic_power"] < 100
    assert "analytic" in capsys.readouterr().out


def test_kick_to_target_analytic_formula_is_the_physics():
    """The closed form alone, checked by simulating its answer (no optimisation)."""
    import jax.numpy as jnp

    from jaxsoccer import physics as ph

    m = _load("kick_to_target")
    p = ph.PhysicsParams()
    for target, rel in (((15.0, -3.0), (0.6, 0.0)), ((18.0, 6.0), (-0.3, 0.5))):
        assert m.analytic(target, rel, 10, p)["power"] < 100  # reachable: no power clipping
        a = m.analytic(target, rel, 10, p)
        loss, ball = m.make_loss(target, rel, 10, p)(jnp.float32(a["power"]), jnp.float32(a["direction"]))
        assert float(loss) ** 0.5 < 2e-3, (target, rel, ball)


# slow (~40 s): it repeats test_research_api's rollout test through the example script; the other examples stay
@pytest.mark.slow
def test_research_vmap_reports_goal_rates(capsys):
    out = _load("research_vmap").main(["--scenario", "1v0", "--games", "4", "--steps", "160", "--frames-per-trial", "150"])
    for name in ("hand-written", "random"):
        assert 0.0 <= out[name] <= 1.0
    assert out["hand-written_episodes"] >= 4  # every game finishes at least one episode in 160 cycles
    assert out["hand-written"] > 0.5  # GO_TO_BALL then SHOOT scores on an empty goal
    assert "goal rate" in capsys.readouterr().out


# slow (~25 s): test_env's facade test plays the same in-process HFO loop in the default run
@pytest.mark.slow
def test_hfo_agent_plays_episodes_to_server_down(capsys):
    from jaxsoccer import hfo

    statuses = _load("hfo_agent").main(["--scenario", "1v0", "--trials", "2", "--frames-per-trial", "100", "--seed", "3"])
    assert statuses[-1] == hfo.SERVER_DOWN and len(statuses) == 3  # 2 trials, then the server goes down
    assert all(s in (hfo.GOAL, hfo.CAPTURED_BY_DEFENSE, hfo.OUT_OF_BOUNDS, hfo.OUT_OF_TIME) for s in statuses[:-1])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == "Episode 3 ended with ServerDown" and len(lines) == 3


def test_sb3_train_without_sb3_exits_with_a_message(capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails as if not installed
    assert _load("sb3_train").main(["--timesteps", "10"]) is None
    assert "pip install 'jaxsoccer[sb3]'" in capsys.readouterr().err


def test_sb3_train_dqn_runs():
    pytest.importorskip("stable_baselines3")
    out = _load("sb3_train").main(["--timesteps", "300", "--learning-starts", "100", "--frames-per-trial", "100", "--eval-episodes", "2"])
    assert 0.0 <= out["goal_rate"] <= 1.0 and out["episodes"] == 2


@pytest.mark.slow  # its hooks and rollouts are tested in test_research_api.py (default run)
def test_research_hooks_penalty_spawn_and_progress_reward(capsys):
    out = _load("research_hooks").main(["--games", "8", "--steps", "120", "--spread", "1.0"])
    assert out["hand-written_episodes"] >= 8 and out["random legal_episodes"] >= 8
    assert out["hand-written"] > out["random legal"]  # shooting from the penalty spot beats random
    assert out["hand-written_return"] > 0  # the ball progresses towards the goal on average
    assert "goal rate" in capsys.readouterr().out


@pytest.mark.slow  # the API it shows is tested in test_research_api.py::test_load_policy_gives_a_jittable_greedy_act
def test_load_policy_example_plays_a_saved_run(tmp_path, capsys):
    from test_research_api import _fake_run

    run, _, _ = _fake_run(str(tmp_path / "run"))
    out = _load("load_policy").main(["--run", run, "--games", "2", "--steps", "50"])
    assert 0.0 <= out["goal_rate"] <= 1.0 or out["episodes"] == 0
    assert "goal rate" in capsys.readouterr().out
