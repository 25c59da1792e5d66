"""The package layout (issue 14): the public API at its documented paths, modules of a readable
size, and one kickable distance, taken from the physics parameters by every layer."""

import glob
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.behaviours.context import hfo_kickable_distance
from jaxsoccer.game import rewards

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "jaxsoccer")


def test_no_module_over_600_lines():
    sizes = {}
    for path in glob.glob(os.path.join(ROOT, "**", "*.py"), recursive=True):
        with open(path) as f:
            sizes[os.path.relpath(path, ROOT)] = sum(1 for _ in f)
    big = {p: n for p, n in sizes.items() if n > 600}
    assert not big, f"modules over 600 lines: {big}"


def test_public_api_paths():
    from jaxsoccer.env import SoccerEnv
    from jaxsoccer.hfo import HFOEnvironment
    from jaxsoccer.render import render_episode, render_state

    assert callable(jaxsoccer.make) and callable(jaxsoccer.register) and callable(render_state) and callable(render_episode)
    env, _ = jaxsoccer.make("1v1")
    assert isinstance(env, SoccerEnv) and isinstance(HFOEnvironment("1v0"), HFOEnvironment)
    for name in (
        "step",
        "rollout",
        "World",
        "Commands",
        "PhysicsParams",
        "new_world",
        "place",
        "kickable",
        "tackle_fail_prob",
        "resolve_collisions",
        "post_bounce",
        "update_stamina",
        "state_flags",
        "N_DRAWS",
        "NONE",
        "DASH",
        "CATCH",
    ):
        assert hasattr(ph, name), name
    ns = {}
    exec("from jaxsoccer.hfo import *", ns)
    assert ns["MOVE"] == 8 and ns["SHOOT"] == 9 and ns["QUIT"] == 14 and ns["SERVER_DOWN"] == 5 and "HFOEnvironment" in ns
    cfg_env, _ = jaxsoccer.make(env.cfg)  # an EnvConfig makes its env too
    assert cfg_env.cfg == env.cfg


def test_kickable_distance_is_derived_from_the_physics_params():
    default = ph.PhysicsParams()
    np.testing.assert_allclose(ph.kickable_area(default, 2), [1.085, 1.085], rtol=1e-6)
    np.testing.assert_allclose(hfo_kickable_distance(default, 2), [1.03, 1.03], rtol=1e-6)
    wide = default.replace(kickable_margin=0.9)
    np.testing.assert_allclose(hfo_kickable_distance(wide, 1), [1.23], rtol=1e-6)


@pytest.mark.parametrize("margin,kickable", [(0.7, False), (0.9, True)])
def test_features_masks_and_rewards_follow_the_kickable_margin(margin, kickable):
    # the ball 1.1 m in front of the agent: outside HFO's default 1.03 m test, inside 1.23 m
    env, params = jaxsoccer.make("1v0", action_set="seed004", action_mask=True, reward="gym_soccer", kickable_margin=margin)
    _, state = env.reset(jax.random.PRNGKey(0), params)
    world = ph.place(state.world, jnp.array([[30.0, 0.0]]), ball_pos=jnp.array([31.1, 0.0]))
    world = world.replace(body=jnp.zeros_like(world.body), vel=jnp.zeros_like(world.vel), ball_vel=jnp.zeros_like(world.ball_vel))
    state = state.replace(world=world)
    obs, _ = env.reset_to(state, params)
    assert (float(obs[0, 5]) > 0) == kickable  # high-level feature 5: able to kick
    mask = np.asarray(env.action_mask(state, params))[0]
    shoot = env.action_names.index("Shoot")
    assert bool(mask[shoot]) == kickable  # seed 004's mask: SHOOT only with the ball
    before = rewards.memory_from(world, env.layout.agent_slots, [1], first_step=False, physics=params.physics)
    before = before.replace(kickable_given=jnp.zeros_like(before.kickable_given))
    terms, after = rewards.compute("gym_soccer", before, world, jnp.int32(0), env.layout.agent_slots, [1], physics=params.physics)
    assert float(terms["first_kickable"][0]) == float(kickable)  # gym-soccer's first-kickable bonus
    assert bool(after.kickable_given[0]) == kickable
