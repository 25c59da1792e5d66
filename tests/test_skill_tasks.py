"""Seed 003's go-to-ball skill task (issue 20 part 1): spawn, success rule, eq. 3.5 observation,
eqs. 3.7-3.10 reward, and that a hand-written low-level policy solves it where random play does not."""

from __future__ import annotations

import math
import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.game import rewards, skill_tasks
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_BOUNDS, OUT_OF_TIME

DASH, TURN = 0, 1


def _placed(env, params, player, body, ball, ball_vel=(0.0, 0.0), vel=(0.0, 0.0)):
    """A reset state with the player and the ball where a test wants them."""
    _, state = env.reset(jax.random.PRNGKey(0), params)
    w = ph.place(state.world, jnp.asarray([player], jnp.float32), ball_pos=jnp.asarray(ball, jnp.float32), ball_vel=jnp.asarray(ball_vel, jnp.float32))
    w = w.replace(body=jnp.asarray([body], jnp.float32), vel=jnp.asarray([vel], jnp.float32))
    return state.replace(world=w, ball_prev=w.ball_pos)


def _act(kind, power=0.0, dash_dir=0.0, turn=0.0):
    return (jnp.asarray([kind], jnp.int32), jnp.asarray([[power, dash_dir, turn, 0.0, 0.0, 0.0]], jnp.float32))


def test_spawn_covers_the_offensive_half_away_from_the_ball():
    env, params = jaxsoccer.make("skill_go_to_ball")
    keys = jax.random.split(jax.random.PRNGKey(1), 512)
    _, st = jax.vmap(env.reset, (0, None))(keys, params)
    ball, pos = np.asarray(st.world.ball_pos), np.asarray(st.world.pos[:, 0])
    for p in (ball, pos):
        assert (p[:, 0] >= 0).all() and (p[:, 0] <= 52.5).all() and (np.abs(p[:, 1]) <= 34.0 + skill_tasks.MIN_START_DIST).all()
    assert ball[:, 0].min() < 5 and ball[:, 0].max() > 47 and ball[:, 1].min() < -29 and ball[:, 1].max() > 29  # the whole half
    assert (np.linalg.norm(ball - pos, axis=1) >= skill_tasks.MIN_START_DIST - 1e-4).all()
    assert np.allclose(np.asarray(st.world.ball_vel), 0.0)  # at rest by default
    body = np.asarray(st.world.body[:, 0])
    assert body.min() < -2.5 and body.max() > 2.5
    env2, p2 = jaxsoccer.make("skill_go_to_ball", ball_speed_max=1.5)
    _, st2 = jax.vmap(env2.reset, (0, None))(keys, p2)
    speed = np.linalg.norm(np.asarray(st2.world.ball_vel), axis=1)
    assert speed.max() <= 1.5 + 1e-5 and speed.max() > 1.2 and np.median(speed) > 0.4
    with pytest.raises(ValueError, match="ball_speed_max = -1.0"):
        jaxsoccer.make("skill_go_to_ball", ball_speed_max=-1.0)


def test_observation_is_eq_3_5_in_server_units():
    env, params = jaxsoccer.make("skill_go_to_ball")
    st = _placed(env, params, player=(10.0, 0.0), body=math.pi / 2, ball=(13.0, 4.0), vel=(0.3, 0.4))
    st = st.replace(world=st.world.replace(stamina=jnp.asarray([6000.0])))
    obs = np.asarray(env.observe(st, params))[0]
    ang = math.atan2(4.0, 3.0) - math.pi / 2  # the ball's direction relative to the body
    np.testing.assert_allclose(obs, [math.sin(ang), math.cos(ang), 5.0, 0.4, -0.3, 0.75], atol=1e-5)
    assert env.observation_space(params).shape == (1, 6)


def test_reward_is_eqs_3_7_to_3_10():
    env, params = jaxsoccer.make("skill_go_to_ball")
    st = _placed(env, params, player=(10.0, 0.0), body=0.0, ball=(13.0, 4.0))
    lay = env.layout
    sides = [lay.side[s] for s in lay.agent_slots]
    k = 1.0 / math.sqrt(2 * math.pi)
    theta = math.atan2(4.0, 3.0)
    for status, contact in ((IN_GAME, 0.0), (GOAL, 100.0)):
        terms, _ = rewards.compute("seed003_go_to_ball", st.reward_mem, st.world, jnp.int32(status), lay.agent_slots, sides)
        np.testing.assert_allclose(float(terms["contact"][0]), contact)
        np.testing.assert_allclose(float(terms["distance"][0]), 5 * k * math.exp(-12.5) - 2.0, rtol=1e-5)
        np.testing.assert_allclose(float(terms["orientation"][0]), k * math.exp(-2 * theta / math.pi**2), rtol=1e-5)
    terms, _ = rewards.compute("skill_success", st.reward_mem, st.world, jnp.int32(GOAL), lay.agent_slots, sides)
    assert float(terms["success"][0]) == 1.0


def test_success_when_kickable_and_failures():
    env, params = jaxsoccer.make("skill_go_to_ball")
    step = jax.jit(env.step_env)
    # the ball 1.3 m ahead: one full-power dash brings it within the 1.085 m kickable area
    st = _placed(env, params, player=(20.0, 0.0), body=0.0, ball=(21.3, 0.0))
    _, st1, r, term, trunc, info = step(jax.random.PRNGKey(2), st, _act(DASH, power=100.0), params)
    assert int(info["status"]) == GOAL and bool(term) and float(info["reward_terms"]["contact"][0]) == 100.0
    # standing still next to a far ball: nothing happens
    st = _placed(env, params, player=(20.0, 0.0), body=0.0, ball=(30.0, 0.0))
    _, _, _, term, _, info = step(jax.random.PRNGKey(3), st, _act(TURN), params)
    assert int(info["status"]) == IN_GAME and not bool(term)
    # a ball rolling into the goal has left play: a failure, not a success
    st = _placed(env, params, player=(20.0, 0.0), body=0.0, ball=(52.0, 0.0), ball_vel=(2.0, 0.0))
    _, _, _, term, _, info = step(jax.random.PRNGKey(4), st, _act(TURN), params)
    assert int(info["status"]) == OUT_OF_BOUNDS and bool(term)


def test_turn_then_dash_solves_it_and_random_play_does_not():
    env, params = jaxsoccer.make("skill_go_to_ball")

    def turn_then_dash(key, obs, state):
        ang = jnp.arctan2(obs[:, 0], obs[:, 1])  # the ball's direction relative to the body
        kind = jnp.where(jnp.abs(ang) > 0.2, TURN, DASH).astype(jnp.int32)
        q = jnp.zeros((1, 6)).at[:, 0].set(100.0).at[:, 2].set(jnp.degrees(ang))
        return kind, q

    hand = jaxsoccer.episodes.summary(jaxsoccer.rollout(env, params, turn_then_dash, jax.random.PRNGKey(5), num_envs=16, num_steps=400))
    rand = jaxsoccer.episodes.summary(jaxsoccer.rollout(env, params, None, jax.random.PRNGKey(5), num_envs=16, num_steps=400))
    assert hand["goal_rate"] > 0.95 and hand["mean_length"] < 120, hand
    assert rand["goal_rate"] < 0.2 and rand[("OutOfTime")] > 0.5, rand
    assert OUT_OF_TIME == 4


def test_eval_report_of_a_skill_task_says_success_rate_and_cycles():
    from types import SimpleNamespace

    from jaxsoccer import evaluate
    from jaxsoccer.algos.config import load_config

    cfg = load_config(os.path.join(os.path.dirname(__file__), "..", "configs", "skill_go_to_ball_ddpg.yaml"))
    trainer = SimpleNamespace(num_agents=1, env=SimpleNamespace(cfg=jaxsoccer.make("skill_go_to_ball")[0].cfg))
    z = np.zeros((1, 4, 1), np.int32)
    o = {
        "finished": np.ones((1, 4), bool),
        "status": np.array([[GOAL, GOAL, OUT_OF_TIME, GOAL]]),
        "length": np.array([[10, 20, 330, 30]]),
        "return": np.zeros((1, 4)),
        "goals": z,
        "passes": z,
        "assists": z,
    }
    rep = evaluate._report(cfg, o, {}, trainer)
    assert rep["task"] == "go_to_ball" and rep["success_rate"] == 0.75 and rep["mean_cycles_to_success"] == 20.0
    assert rep["success_rate_ci95"] == rep["goal_rate_ci95"]


def test_evaluation_of_a_parameterised_action_policy_runs():
    """P-DDPG's actions are (types, parameters) tuples: the flat-batch evaluation handles them."""
    from jaxsoccer import evaluate
    from jaxsoccer.algos.config import load_config
    from jaxsoccer.train import make_train

    sets = ["train.eval_episodes=4", "train.eval_max_steps=20", "train.num_envs=2", "train.total_env_steps=40000", "train.chunk_env_steps=20000"]
    cfg = load_config(os.path.join(os.path.dirname(__file__), "..", "configs", "skill_go_to_ball_ddpg.yaml"), sets)
    trainer = make_train(cfg)
    points, _ = trainer.grid()
    policy = evaluate.policy_template(trainer, len(points), cfg.train.seeds)
    rep = evaluate.evaluate_policy(trainer, policy, 4, seed=0, points=points)
    assert rep["episodes"] == 4 and rep["task"] == "go_to_ball" and 0.0 <= rep["success_rate"] <= 1.0
