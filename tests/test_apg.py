"""The analytic policy gradient learner (issue 20): its gradient through the differentiable env
matches finite differences on a short horizon, the surrogates keep the simulated values, the
polar head and the input normalisation map as documented, and bad settings are refused."""

from __future__ import annotations

import os

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.algos import config as C
from jaxsoccer.algos import hparams as H
from jaxsoccer.algos import networks
from jaxsoccer.algos.loop import Trainer
from jaxsoccer.game import actions as act

APG_YAML = """
env:
  scenario: skill_go_to_ball
  overrides: {actions: dash, differentiable: true, reward: approach_ball, player_rand: 0.0, dash_angle_step: 0.0}
algo:
  name: apg
  actor_lr: 1.0e-3
  normalise_obs: true
  learning_starts: 0
  actor: {hidden: [16]}
  noise: {sigma: 0.0}
  apg: {horizon: 6, head: polar}
train: {num_envs: 4, total_env_steps: 48, chunk_env_steps: 24, eval_episodes: 4, eval_max_steps: 20}
"""


def _segment(trainer, hp):
    """The APG objective of one segment as a function of the policy parameters (what
    ``Trainer._apg_update`` differentiates), from a fixed runner and keys."""
    runner = trainer.init(jax.random.PRNGKey(3), hp)
    runner, step_keys, _ = trainer._iteration_keys(runner)
    acc = trainer._zero_acc()

    def f(params):
        def one(c, k):
            r, a, row = trainer._env_step(c[0], k, hp, trainer.env_params, c[1])
            return (r, a), row.reward

        start = runner.replace(learner=runner.learner.replace(params=params))
        _, rewards = jax.lax.scan(one, (start, acc), step_keys)
        return trainer.learner.segment_return(rewards, hp.gamma)

    return f, runner.learner.params


def test_apg_gradient_matches_finite_differences_on_a_short_horizon():
    cfg = C.loads(APG_YAML)
    trainer = Trainer(cfg)
    hp = H.from_config(cfg)
    f, p0 = _segment(trainer, hp)
    # away from the polar head's origin (the initial outputs are ~0.003 long, where the
    # direction turns faster than a finite difference resolves)
    p0 = jax.tree_util.tree_map_with_path(lambda path, x: x * 200.0 if "out" in jax.tree_util.keystr(path) else x, p0)
    grads = jax.jit(jax.grad(f))(p0)
    fj = jax.jit(f)
    d = jax.tree_util.tree_map(lambda x: jax.random.normal(jax.random.PRNGKey(x.size), x.shape, x.dtype), p0)
    analytic = float(sum(jnp.sum(g * v) for g, v in zip(jax.tree_util.tree_leaves(grads), jax.tree_util.tree_leaves(d))))
    eps = 1e-3
    shift = lambda s: jax.tree_util.tree_map(lambda x, v: x + s * eps * v, p0, d)
    fd = (float(fj(shift(1.0))) - float(fj(shift(-1.0)))) / (2 * eps)
    assert abs(analytic) > 1e-3  # the policy does move the player
    assert fd == pytest.approx(analytic, rel=0.05, abs=2e-3)


@pytest.mark.slow
def test_apg_learns_to_close_the_distance_in_a_few_chunks():
    """Two chunks of APG on the go-to-ball task raise the segment return (the distance closed)
    above the untrained policy's."""
    cfg = C.loads(APG_YAML, ["algo.actor_lr=1e-2", "algo.apg.horizon=16", "train.num_envs=32", "train.chunk_env_steps=2048", "train.total_env_steps=8192"])
    trainer = Trainer(cfg)
    hp = H.from_config(cfg)
    runner = jax.jit(trainer.init)(jax.random.PRNGKey(0), hp)
    chunk = jax.jit(trainer.chunk)
    rets = []
    for _ in range(trainer.num_chunks):
        runner, m = chunk(runner, hp)
        rets.append(float(m["q_mean"]))
    assert rets[-1] > rets[0] + 0.5, rets


def test_straight_through_surrogates_keep_the_values():
    # the dash direction: the value is quantised either way; the derivative is 0 or 1 by the flag
    f = ph.quantise_dash_direction
    assert float(f(30.0, 45.0, True, 1.0)) == float(f(30.0, 45.0, True, 0.0)) == 45.0
    assert float(jax.grad(f)(30.0, 45.0, True, 1.0)) == 1.0
    assert float(jax.grad(f)(30.0, 45.0, False, 0.0)) == 0.0
    # HFO's 0.001 rounding of commands: exact values, derivative 1
    x = jnp.float32(12.34567)
    assert float(act._r3(x)) == pytest.approx(12.346, abs=1e-6)
    assert float(jax.grad(act._r3)(x)) == 1.0
    # the env's dash power reaches the reward with a gradient (0 before: the rounding was flat)
    env, p = jaxsoccer.make("skill_go_to_ball", actions="dash", differentiable=True, reward="approach_ball", dash_direction_straight_through=1.0)
    _, st = env.reset(jax.random.PRNGKey(0), p)

    def reward(power):
        a = jnp.stack([power, 0.0])[None]
        return env.step_env(jax.random.PRNGKey(1), st, a, p)[2][0]

    assert abs(float(jax.grad(reward)(0.5))) > 1e-3


def test_polar_head_and_feature_normaliser():
    cfg = C.loads(APG_YAML)
    learner = Trainer(cfg).learner
    out = jnp.asarray([[0.0, 1.0], [-1.0, 0.0], [0.3, 0.4], [1.0, 1.0]])
    a = np.asarray(learner.to_env(out))
    assert np.allclose(a[:, 0], [1.0, 1.0, 0.5, 1.0], atol=1e-5)  # the length (capped at 1) is the power
    assert np.allclose(a[:, 1], [0.5, 1.0, np.arctan2(0.4, 0.3) / np.pi, 0.25], atol=1e-5)  # the angle / pi
    shift, scale = networks.feature_normaliser(np.array([[0.0, -2.0, -np.inf]]), np.array([[10.0, 2.0, np.inf]]))
    x = (np.array([0.0, 10.0]) - shift[0]) * scale[0]
    assert np.allclose(x, [-1.0, 1.0]) and scale[1] == 0.5 and (shift[2], scale[2]) == (0.0, 1.0)


@pytest.mark.parametrize(
    "sets, needle",
    [
        (["env.overrides.differentiable=false"], "differentiable"),
        (["env.overrides.actions=low_level"], "needs a continuous"),
        (["algo.apg.head=spiral"], "algo.apg.head"),
    ],
)
def test_apg_refuses_what_it_cannot_differentiate(sets, needle):
    with pytest.raises(ValueError, match=needle):
        Trainer(C.loads(APG_YAML, sets))


def test_normalise_obs_is_refused_for_dqn():
    with pytest.raises(ValueError, match="normalise_obs"):
        C.loads("env: {scenario: 1v0}\nalgo: {name: dqn, normalise_obs: true}\n")


def test_dash_direction_warning_under_vmap_is_one_batched_call(monkeypatch):
    """Under ``vmap`` the warning's host call sees the whole batch at once (a per-game debug
    callback made APG's gradient 20x slower); it still fires only where a quantised dash is
    differentiated without the straight-through surrogate."""
    import warnings

    calls = []
    real = ph._warn_dash_direction

    def spy(flags):
        calls.append(np.shape(flags))
        return real(flags)

    monkeypatch.setattr(ph, "_warn_dash_direction", spy)
    monkeypatch.setitem(ph._warned, "dash_direction", False)
    g = jax.jit(jax.vmap(jax.grad(ph.quantise_dash_direction), (0, None, 0, None)))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = g(jnp.asarray([10.0, 30.0, 50.0]), 45.0, jnp.asarray([False, False, False]), 0.0)
        assert np.allclose(np.asarray(out), 0.0) and not w
        g(jnp.asarray([10.0, 30.0, 50.0]), 45.0, jnp.asarray([False, True, False]), 0.0)
        assert len(w) == 1
    assert calls and all(c == (3,) for c in calls)  # one call per batch of 3, never per game
