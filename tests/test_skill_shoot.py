"""Seed 003's shoot-to-goal skill task (issue 20): spawn, eq. 3.11 observation, HFO's statuses as
the task's outcome, the continuous KICK mode and the smooth ball_to_goal reward."""

from __future__ import annotations

import math
import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer.game import skill_tasks
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_BOUNDS


def _placed(env, params, player, body_deg, ball):
    _, state = env.reset(jax.random.PRNGKey(0), params)
    w = state.world
    pos = w.pos.at[0].set(jnp.asarray(player, w.pos.dtype))
    w = w.replace(
        pos=pos, vel=jnp.zeros_like(w.vel), body=w.body.at[0].set(math.radians(body_deg)), ball_pos=jnp.asarray(ball, w.pos.dtype), ball_vel=jnp.zeros(2)
    )
    state = state.replace(world=w, ball_prev=w.ball_pos)
    return env._trial_start_memory(state, params)


def test_shoot_spawn_places_the_ball_kickable_within_30_m_of_the_goal():
    env, params = jaxsoccer.make("skill_shoot_to_goal")
    _, st = jax.vmap(env.reset, (0, None))(jax.random.split(jax.random.PRNGKey(2), 512), params)
    ball, me = np.asarray(st.world.ball_pos), np.asarray(st.world.pos[:, 0])
    d_goal = np.linalg.norm(ball - [52.5, 0.0], axis=1)
    assert d_goal.max() <= skill_tasks.SHOOT_RADIUS + 1e-4 and d_goal.min() < 5 and d_goal.max() > 27
    assert (ball[:, 0] >= 52.5 - skill_tasks.SHOOT_RADIUS - 1e-4).all() and (ball[:, 0] <= 52.5 + 1e-4).all() and (np.abs(ball[:, 1]) <= 33.0 + 1e-4).all()
    d = np.linalg.norm(ball - me, axis=1)
    assert (d >= 0.4 - 1e-4).all() and (d <= 0.9 + 1e-4).all()  # inside HFO's 1.03 m kickable test
    assert np.allclose(np.asarray(st.world.ball_vel), 0.0)
    env2, p2 = jaxsoccer.make("skill_shoot_vs_keeper")
    _, st2 = env2.reset(jax.random.PRNGKey(1), p2)
    assert np.allclose(np.asarray(st2.world.pos[1]), [51.5, 0.0]) and bool(st2.world.goalie[1])


def test_shoot_observation_is_eq_3_11():
    env, params = jaxsoccer.make("skill_shoot_to_goal")
    st = _placed(env, params, (40.0, 0.0), 90.0, (40.2, 0.5))  # facing +y; the ball ahead-left
    o = np.asarray(env.observe(st, params))[0]
    assert np.allclose(o[:2], [0.5, -0.2], atol=1e-5)  # ball in the body frame (x ahead, y to the left)
    assert np.allclose(o[2:4], 0.0)
    assert o[4] == pytest.approx(math.hypot(12.3, 0.5), abs=1e-4)
    half = 14.02 / 2
    for i, y in ((5, -half), (7, half)):
        ang = math.atan2(y, 12.5) - math.pi / 2
        assert np.allclose(o[i : i + 2], [math.sin(ang), math.cos(ang)], atol=1e-5)
    lo, hi = env.observation_space(params).low, env.observation_space(params).high
    assert (o >= lo[0]).all() and (o <= hi[0]).all()


@pytest.mark.parametrize("aim_y, outcome", [(0.0, GOAL), (20.0, OUT_OF_BOUNDS)])
def test_a_full_kick_scores_or_misses_out_of_bounds(aim_y, outcome):
    env, params = jaxsoccer.make("skill_shoot_to_goal", actions="kick", reward="ball_to_goal")
    st = _placed(env, params, (39.4, 0.0), 0.0, (40.0, 0.0))
    direction = math.degrees(math.atan2(aim_y, 12.5))
    step = jax.jit(env.step_env)
    a = jnp.asarray([[1.0, direction / 180.0]])
    total, d0 = 0.0, 12.5
    for t in range(60):
        _, st, r, term, trunc, info = step(jax.random.PRNGKey(t), st, a, params)
        total += float(r[0])
        if int(info["status"]) != IN_GAME:
            break
    assert int(info["status"]) == outcome
    if outcome == GOAL:  # ball_to_goal: the metres closed (+ 1 on the goal)
        d_end = float(np.linalg.norm(np.asarray(st.world.ball_pos) - [52.5, 0.0]))
        assert total == pytest.approx(d0 - d_end + 1.0, abs=1e-3)


def test_kick_mode_sends_nothing_unless_kickable_and_clips_power():
    env, params = jaxsoccer.make("skill_shoot_to_goal", actions="kick")
    far = _placed(env, params, (30.0, 0.0), 0.0, (40.0, 0.0))
    _, st, *_, info = env.step_env(jax.random.PRNGKey(0), far, jnp.asarray([[1.0, 0.0]]), params)
    assert not bool(info["last_action_ok"][0]) and np.allclose(np.asarray(st.world.ball_pos), [40.0, 0.0])
    near = _placed(env, params, (39.4, 0.0), 0.0, (40.0, 0.0))
    _, st0, *_ = env.step_env(jax.random.PRNGKey(0), near, jnp.asarray([[-0.5, 0.0]]), params)  # power < 0: clipped to 0
    assert float(np.linalg.norm(np.asarray(st0.world.ball_vel))) < 1e-3


@pytest.mark.parametrize(
    "scenario, obs, actions",
    [("skill_go_to_ball", "skill_go_to_ball", "dash"), ("skill_shoot_to_goal", "skill_shoot", "kick"), ("skill_shoot_vs_keeper", "skill_shoot", "low_level")],
)
def test_skill_scenarios_keep_the_env_contract_and_are_deterministic(scenario, obs, actions):
    from test_env import _contract, compiled

    _contract(scenario, obs, actions)
    env, params, reset, step = compiled(scenario, obs, actions)
    keys = jax.random.split(jax.random.PRNGKey(4), 3)

    def play(keys):
        o, s = jax.vmap(reset, (0, None))(keys, params)
        for t in range(4):
            a = jax.vmap(lambda k: env.action_space(params).sample(k))(jax.random.split(jax.random.PRNGKey(t), 3))
            o, s, *_ = jax.vmap(step, (0, 0, 0, None))(jax.random.split(jax.random.PRNGKey(10 + t), 3), s, a, params)
        return o

    assert np.array_equal(np.asarray(play(keys)), np.asarray(play(keys)))


@pytest.mark.parametrize("scenario, kw", [("skill_go_to_ball", {}), ("skill_shoot_to_goal", {"actions": "kick"})])
def test_skill_scenarios_pass_gymnasium_check_env(scenario, kw):
    import gymnasium as gym
    from test_gymnasium import _check

    from jaxsoccer.wrappers.gymnasium import gym_id

    assert _check(gym.make(gym_id(scenario), render_mode="rgb_array", **kw).unwrapped) == []
