"""The research hooks: reward and spawn functions, jaxsoccer.rollout, load_policy, --import,
scenario names of overridden team sizes, the dash-direction gradient warning."""

from __future__ import annotations

import json
import os
import textwrap
import warnings

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.algos import config as C
from jaxsoccer.game import hooks
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_BOUNDS

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def ball_progress(prev_state, state, status, params):
    """+x progress of the ball this cycle, for every controlled agent; 10 on a goal."""
    A = 1
    return jnp.full((A,), state.world.ball_pos[0] - prev_state.world.ball_pos[0]) + 10.0 * (status == GOAL)


def near_goal_spawn(key, params, layout):
    """Ball on the penalty spot +- 2 m, attacker 1 m behind it, goalie on its line."""
    u = jax.random.uniform(key, (2,), minval=-2.0, maxval=2.0)
    ball = jnp.array([41.5, 0.0]) + u
    pos = jnp.zeros((layout.num_players, 2)).at[0].set(ball - jnp.array([1.0, 0.0]))
    pos = pos.at[1:].set(jnp.array([51.5, 0.0]))
    return {"ball_pos": ball, "pos": pos, "body": jnp.zeros((layout.num_players,))}


def test_reward_hook_by_function_and_by_name():
    env, params = jaxsoccer.make("1v0", reward=ball_progress, offense_on_ball=1)
    name = hooks.hook_name(ball_progress)
    shoot = jnp.array([env.action_names.index("Shoot")])
    assert env.cfg.reward == name  # the config names the hook: hashable and serialisable
    obs, s0 = env.reset(jax.random.PRNGKey(0), params)
    step = jax.jit(env.step_env)
    rewards, statuses = [], []
    state = s0
    for t in range(40):
        prev = state
        _, state, r, term, trunc, info = step(jax.random.PRNGKey(t), state, shoot, params)
        want = float(state.world.ball_pos[0] - prev.world.ball_pos[0]) + 10.0 * (int(info["status"]) == GOAL)
        np.testing.assert_allclose(np.asarray(r), [want], rtol=1e-5, atol=1e-6)
        assert set(info["reward_terms"]) == {name}
        rewards.append(float(r[0]))
        statuses.append(int(info["status"]))
        if term or trunc:
            break
    assert max(rewards) > 0.5  # the shot moved the ball towards the goal
    jaxsoccer.register_reward("progress", ball_progress)
    env2, _ = jaxsoccer.make("1v0", reward="progress")
    assert env2.cfg.reward == "progress"
    with pytest.raises(ValueError, match="built in"):
        jaxsoccer.register_reward("hfo", ball_progress)
    with pytest.raises(ValueError, match="already registered"):
        jaxsoccer.register_reward("progress", near_goal_spawn)

    def wrong_shape(prev, state, status, params):
        return jnp.zeros((3,))

    env3, p3 = jaxsoccer.make("1v0", reward=wrong_shape)
    _, s3 = env3.reset(jax.random.PRNGKey(0), p3)
    with pytest.raises(ValueError, match=r"returned shape \(3,\).*\(1,\)"):
        env3.step(jax.random.PRNGKey(1), s3, jnp.array([0]), p3)
    with pytest.raises(ValueError, match="unknown reward set 'nope'.*register_reward"):
        jaxsoccer.make("1v0", reward="nope")


def test_spawn_hook_places_every_trial():
    env, params = jaxsoccer.make("1v1", spawn=near_goal_spawn, frames_per_trial=20)
    obs, state = env.reset(jax.random.PRNGKey(3), params)
    ball = np.asarray(state.world.ball_pos)
    assert np.all(np.abs(ball - [41.5, 0.0]) <= 2.0 + 1e-6)
    np.testing.assert_allclose(np.asarray(state.world.pos[0]), ball - [1.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(np.asarray(state.world.pos[1]), [51.5, 0.0], atol=1e-5)
    np.testing.assert_allclose(np.asarray(state.world.vel), 0.0)
    step = jax.jit(env.step)
    starts = 0
    for t in range(60):  # trials end within 20 frames, and each next one spawns from the hook
        obs, state, r, term, trunc, info = step(jax.random.PRNGKey(100 + t), state, jnp.array([0]), params)
        if term or trunc:
            starts += 1
            b = np.asarray(state.world.ball_pos)
            assert np.all(np.abs(b - [41.5, 0.0]) <= 2.0 + 1e-6), b
            np.testing.assert_allclose(np.asarray(state.world.pos[0]), b - [1.0, 0.0], atol=1e-5)
    assert starts >= 2

    def bad(key, params, layout):
        return {"ball_pos": jnp.zeros(2), "pos": jnp.zeros((5, 2))}

    env_bad, pb = jaxsoccer.make("1v1", spawn=bad)
    with pytest.raises(ValueError, match=r"pos has shape \(5, 2\); this game \(2 players\) needs \(2, 2\)"):
        env_bad.reset(jax.random.PRNGKey(0), pb)
    with pytest.raises(ValueError, match="unknown spawn 'nowhere'"):
        jaxsoccer.make("1v1", spawn="nowhere")


def test_rollout_reports_consistent_episodes():
    env, params = jaxsoccer.make("1v0", frames_per_trial=120)
    E, T = 8, 400  # 8 envs: split over the 2 CPU devices when there are 2
    eps = jaxsoccer.rollout(env, params, None, jax.random.PRNGKey(1), num_envs=E, num_steps=T)
    n = eps["status"].shape[0]
    assert n > E and eps["return"].shape == (n, 1) and eps["goals"].shape == (n, 1)
    assert set(np.unique(eps["status"])) <= {1, 2, 3, 4}
    # hfo reward: +1 goal, -1 out of bounds, 0 out of time; the only attacker scores every goal
    want = np.where(eps["status"] == GOAL, 1.0, np.where(eps["status"] == OUT_OF_BOUNDS, -1.0, 0.0))
    np.testing.assert_allclose(eps["return"][:, 0], want)
    np.testing.assert_array_equal(eps["goals"][:, 0], (eps["status"] == GOAL).astype(int))
    for e in range(E):  # the episodes of one env tile its steps: lengths are the gaps of end steps
        ends = eps["end_step"][eps["env"] == e]
        lengths = eps["length"][eps["env"] == e]
        np.testing.assert_array_equal(lengths, np.diff(np.concatenate([[-1], ends])))
    assert 0 <= int(eps["unfinished"]) <= E
    s = jaxsoccer.episodes.summary(eps)
    assert s["episodes"] == n and abs(s["goal_rate"] - np.mean(eps["status"] == GOAL)) < 1e-12
    lo, hi = s["goal_rate_ci95"]
    assert lo <= s["goal_rate"] <= hi
    # a hand-written policy through the same function: go to the ball, shoot when kickable (feature 5)
    shoot, go = env.action_names.index("Shoot"), env.action_names.index("Go_To_Ball")
    hand = lambda k, obs, state: jnp.where(obs[:, 5] > 0, shoot, go).astype(jnp.int32)
    eps2 = jaxsoccer.rollout(env, params, hand, jax.random.PRNGKey(1), num_envs=E, num_steps=T)
    assert jaxsoccer.episodes.summary(eps2)["goal_rate"] > s["goal_rate"]
    with pytest.raises(ValueError, match="num_envs = 0 must be an integer >= 1"):
        jaxsoccer.rollout(env, params, None, jax.random.PRNGKey(0), num_envs=0, num_steps=5)


def test_masked_random_draws_only_legal_actions():
    env, params = jaxsoccer.make("1v1")
    pol = jaxsoccer.episodes.masked_random(env, params)
    obs, state = env.reset(jax.random.PRNGKey(0), params)
    mask = np.asarray(env.action_mask(state, params))
    draws = np.asarray(jax.vmap(lambda k: pol(k, obs, state))(jax.random.split(jax.random.PRNGKey(1), 500)))
    assert mask[0, draws[:, 0]].all() and not mask.all()


def _fake_run(out, sets=()):
    """A run folder as train writes it (config + zero-initialised policy), without training."""
    from jaxsoccer.evaluate import policy_template
    from jaxsoccer.train import make_train
    from jaxsoccer.util import checkpoint

    cfg = C.load_config(os.path.join(ROOT, "configs", "smoke.yaml"), list(sets))
    trainer = make_train(cfg)
    points, _ = trainer.grid()
    os.makedirs(out, exist_ok=True)
    template = policy_template(trainer, len(points), cfg.train.seeds)
    noisy = jax.tree.map(lambda x: np.asarray(jax.random.normal(jax.random.PRNGKey(x.size), x.shape), x.dtype), template)
    checkpoint.save(os.path.join(out, "policy.msgpack"), noisy)
    meta = {"format": "jaxsoccer-policy-1", "learner": cfg.algo.name, "config": C.to_dict(cfg), "grid_points": points, "seeds": cfg.train.seeds}
    with open(os.path.join(out, "policy.json"), "w") as fh:
        json.dump(meta, fh)
    return out, trainer, jax.tree.map(lambda x: x[0, 0], noisy)


def test_load_policy_gives_a_jittable_greedy_act(tmp_path):
    run, trainer, net = _fake_run(str(tmp_path / "run"))
    pol = jaxsoccer.load_policy(run)
    obs, state = pol.env.reset(jax.random.PRNGKey(0), pol.params)
    a = jax.jit(pol.act)(obs, jax.random.PRNGKey(1))
    stack = obs[None].astype(trainer.obs_dtype)
    if pol.frame_stack == 1:
        want = trainer.learner.greedy(net, stack, jnp.ones((1, trainer.num_agents, 1), bool))
        np.testing.assert_array_equal(np.asarray(a), np.asarray(want[0]))
    eps = jaxsoccer.rollout(pol.env, pol.params, pol, jax.random.PRNGKey(2), num_envs=2, num_steps=60)
    assert eps["status"].ndim == 1
    with pytest.raises(ValueError, match="seed 3 out of range"):
        jaxsoccer.load_policy(run, seed=3)
    with pytest.raises(ValueError, match="holds no saved policy"):
        jaxsoccer.load_policy(str(tmp_path / "empty"))


def test_imports_register_user_scenarios_before_the_config_is_checked(tmp_path, monkeypatch, capsys):
    mod = tmp_path / "my_research.py"
    mod.write_text(
        textwrap.dedent(
            """
            import jax.numpy as jnp
            import jaxsoccer
            from jaxsoccer.registry import scenario_factory
            from jaxsoccer.game.params import EnvConfig

            def dribble_bonus(prev, state, status, params):
                return jnp.where(status == 1, 1.0, -0.01)[None]

            jaxsoccer.register_reward("dribble_bonus", dribble_bonus, overwrite=True)
            jaxsoccer.register("my_1v0", scenario_factory(EnvConfig(name="my_1v0", reward="dribble_bonus")), overwrite=True)
            """
        )
    )
    text = f"env: {{scenario: my_1v0, imports: ['{mod}']}}\nalgo: {{name: dqn}}\n"
    cfg = C.loads(text)
    assert cfg.env.imports == (str(mod),)
    env, _ = jaxsoccer.make("my_1v0")
    assert env.cfg.reward == "dribble_bonus"
    with pytest.raises(C.ConfigError, match="env.imports: import 'no_such_module_xyz' failed: ModuleNotFoundError"):
        C.loads("env: {scenario: 1v0, imports: [no_such_module_xyz]}\n")
    assert C.with_imports(C.loads("env: {scenario: 1v0}\n"), ["a.b"]).env.imports == ("a.b",)
    from jaxsoccer import train

    assert train.main(["--config", os.path.join(ROOT, "configs", "smoke.yaml"), "--import", "no_such_module_xyz", "--out", str(tmp_path / "r")]) == 2
    assert "no_such_module_xyz" in capsys.readouterr().err and not (tmp_path / "r").exists()


def test_overridden_team_sizes_rename_the_scenario():
    assert jaxsoccer.make("2v2", offense_npcs=2)[0].cfg.name == "3v2"
    assert jaxsoccer.make("1v1", defense_npcs=3)[0].cfg.name == "1v3"
    assert jaxsoccer.make("2v2", offense_agents=2, offense_npcs=0)[0].cfg.name == "2v2_agents2v0"
    assert jaxsoccer.make("defense_1v2", offense_npcs=2)[0].cfg.name == "defense_2v2"
    assert jaxsoccer.make("2v2", frames_per_trial=100)[0].cfg.name == "2v2"
    assert jaxsoccer.make("2v2", offense_npcs=2, name="mine")[0].cfg.name == "mine"


def test_dash_direction_gradient_warns_once_where_it_is_quantised(monkeypatch):
    monkeypatch.setitem(ph._warned, "dash_direction", False)
    f = ph.quantise_dash_direction
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert float(jax.grad(f)(30.0, 45.0, False)) == 0.0  # nobody dashes: no warning
        assert not w
        assert float(jax.grad(f)(30.0, 45.0, True)) == 0.0  # a quantised dash: flat, and said once
        assert float(jax.jit(jax.grad(f))(30.0, 45.0, True)) == 0.0
        assert float(jax.grad(f, 1)(100.0, 45.0, True)) == 2.0  # d/dstep of step * round(dir / step)
        jax.effects_barrier()
    assert sum("dash_angle_step" in str(x.message) for x in w) == 1
    monkeypatch.setitem(ph._warned, "dash_direction", False)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert float(jax.grad(f)(30.0, 0.0, True)) == 1.0  # step 0: the direction passes through, no warning
        assert float(f(30.0, 45.0, True)) == 45.0 and float(f(30.0, 0.0, True)) == 30.0
        # a kick's gradient w.r.t. its direction (the same command field) says nothing about dashes
        world = ph.place(
            ph.new_world(1, side=jnp.array([1]), unum=jnp.array([1]), goalie=jnp.array([False])), jnp.zeros((1, 2)), ball_pos=jnp.array([0.5, 0.0])
        )

        def ball_y(direction):
            cmd = ph.Commands.none(1).replace(kind=jnp.array([ph.KICK]), power=jnp.array([50.0]), angle=jnp.array([direction]))
            return ph.step(world, cmd, ph.PhysicsParams(), differentiable=True).ball_pos[1]

        assert abs(float(jax.grad(ball_y)(10.0))) > 1e-4
        jax.effects_barrier()
    assert not w
    # through the whole dash: with dash_angle_step = 0 the direction gradient matches finite differences
    p = ph.PhysicsParams().replace(dash_angle_step=0.0)
    world = ph.place(ph.new_world(1, side=jnp.array([1]), unum=jnp.array([1]), goalie=jnp.array([False])), jnp.zeros((1, 2)))

    def x_after(direction):
        cmd = ph.Commands.none(1).replace(kind=jnp.array([ph.DASH]), power=jnp.array([100.0]), angle=jnp.array([direction]))
        return ph.step(world, cmd, p, differentiable=True).pos[0, 1]

    g = float(jax.grad(x_after)(30.0))
    fd = (float(x_after(30.01)) - float(x_after(29.99))) / 0.02
    assert abs(g - fd) < 1e-3 * max(1.0, abs(fd)) and abs(g) > 1e-4
    assert IN_GAME == 0
