"""DDPGfD-style replay burn-in (issue 20): the low-level action that reproduces a behaviour's
command (inverting HFO's low-level conversion), and the burn-in filling the replay with HFO's
GO_TO_BALL in the learner's stored-action format."""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import physics as ph
from jaxsoccer.game import actions as act
from jaxsoccer.game import demonstrations as demo
from jaxsoccer.game.params import EnvParams

PARAMS = EnvParams()


def _world(vel=(0.4, 0.3)):
    w = ph.new_world(1)
    return w.replace(pos=jnp.asarray([[10.0, 5.0]]), vel=jnp.asarray([vel]), ball_pos=jnp.asarray([10.5, 5.2]))


@pytest.mark.parametrize(
    "kind, power, angle",
    [(ph.DASH, 73.0, 45.0), (ph.DASH, -40.0, 180.0), (ph.TURN, 91.5, 0.0), (ph.TURN, -150.0, 0.0), (ph.KICK, 55.0, -30.0), (ph.TACKLE, 0.0, 120.0)],
)
def test_the_low_level_action_sends_the_behaviours_command(kind, power, angle):
    w = _world()
    # a behaviour's command: TURN carries the server moment in the angle slot
    ang = angle if kind != ph.TURN else power
    atype, p = demo.low_level_of(w, PARAMS, 0, jnp.asarray(kind), jnp.asarray(0.0 if kind == ph.TURN else power), jnp.asarray(ang))
    k2, pw2, a2, ok = act.low_level_command(w, PARAMS, 0, atype, p)
    assert int(k2) == kind and bool(ok)
    np.testing.assert_allclose(float(a2), ang, atol=2e-3)
    if kind in (ph.DASH, ph.KICK):
        np.testing.assert_allclose(float(pw2), power, atol=2e-3)


def test_no_command_becomes_the_turn_0_placeholder():
    atype, p = demo.low_level_of(_world(), PARAMS, 0, jnp.asarray(ph.NONE), jnp.asarray(0.0), jnp.asarray(0.0))
    assert int(atype) == 1 and np.all(np.asarray(p) == 0.0)


def test_burn_in_fills_the_replay_with_go_to_ball_in_the_stored_action_format():
    from jaxsoccer.algos.config import load_config
    from jaxsoccer.train import make_train

    sets = [
        "train.num_envs=4",
        "train.total_env_steps=4000",
        "train.chunk_env_steps=2000",
        "algo.demonstrations.env_steps=64",
        "algo.buffer_size=1000",
        "algo.batch_size=32",
    ]
    cfg = load_config(os.path.join(os.path.dirname(__file__), "..", "configs", "skill_go_to_ball_ddpgfd.yaml"), sets)
    trainer = make_train(cfg)
    runner = jax.jit(lambda k: trainer.init(k, trainer.default_hparams()))(jax.random.PRNGKey(0))
    assert int(runner.env_steps) == 0  # the burn-in is not in the training budget
    assert int(runner.demos.size) == 16  # rows of the 4 env streams: 16 vectorised steps
    assert int(runner.buffer.size) == 0  # the learner's own replay starts empty
    stored = np.asarray(runner.demos.data.action)[:16].reshape(64, -1)
    types = stored[:, :4]
    # one type chosen (+1), the others -1; GO_TO_BALL dashes or turns, never kicks or tackles
    assert np.all(np.sum(types == 1.0, -1) == 1) and np.all(np.isin(np.argmax(types, -1), [0, 1]))
    assert np.all(np.abs(stored) <= 1.0)
    # the stored outputs map back to low-level actions the env accepts
    t, p = trainer.learner.to_env(jnp.asarray(stored)[:, None], None)
    assert set(np.unique(np.asarray(t))) <= {0, 1} and np.all(np.isfinite(np.asarray(p)))
    # a chunk of training keeps the store as it was and mixes it into the updates
    after, metrics = jax.jit(trainer.chunk)(runner, trainer.default_hparams())
    np.testing.assert_array_equal(np.asarray(after.demos.data.action), np.asarray(runner.demos.data.action))
    assert int(after.buffer.size) > 0 and int(metrics["updates"]) > 0


def test_demonstrations_need_ddpg_on_low_level_actions():
    from jaxsoccer.algos.config import ConfigError, load_config

    path = os.path.join(os.path.dirname(__file__), "..", "configs", "skill_go_to_ball_ddpgfd.yaml")
    with pytest.raises(ConfigError, match=r"algo.demonstrations.env_steps: got 0, allowed: > 0 with a behaviour"):
        load_config(path, ["algo.demonstrations.env_steps=0"])
    with pytest.raises(ConfigError, match=r"algo.demonstrations.prob: got 1.5"):
        load_config(path, ["algo.demonstrations.prob=1.5"])
    with pytest.raises(ConfigError, match=r"algo.demonstrations.behaviour: got 'walk'"):
        load_config(path, ["algo.demonstrations.behaviour=walk"])
