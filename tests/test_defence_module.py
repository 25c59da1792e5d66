"""The scripted defence's decision module (behaviours.defence_module): the same commands as the
agent2d defender it makes explicit, the expert's decisions on hand-built states, deployed modules
(hooks) and the env's ``defense_decisions``."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import behaviours as sk
from jaxsoccer.behaviours import defence_module as dm
from jaxsoccer.game import hooks
from jaxsoccer.game import scripted as npc
from jaxsoccer.game.defence_decisions import defender_features, feature_count, feature_names
from jaxsoccer.imitation.record import field_defenders, recording_env


@pytest.fixture(scope="module")
def states_3v3():
    """512 random 3v3 states (players, ball, velocities and bodies uniform over the HFO area; a
    third of them with the ball next to an attacker), no env step compiled."""
    env, params = recording_env("3v3")
    n, P = 512, env.layout.num_players
    _, st = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.PRNGKey(3), n), params)
    k = jax.random.split(jax.random.PRNGKey(4), 6)
    pos = jax.random.uniform(k[0], (n, P, 2), minval=jnp.array([-5.0, -30.0]), maxval=jnp.array([52.0, 30.0]))
    vel = jax.random.uniform(k[1], (n, P, 2), minval=-0.6, maxval=0.6)
    body = jax.random.uniform(k[2], (n, P), minval=-jnp.pi, maxval=jnp.pi)
    ball = jax.random.uniform(k[3], (n, 2), minval=jnp.array([-5.0, -30.0]), maxval=jnp.array([52.0, 30.0]))
    near = pos[:, 0] + jax.random.uniform(k[4], (n, 2), minval=-0.8, maxval=0.8)
    ball = jnp.where((jnp.arange(n) % 3 == 0)[:, None], near, ball)
    bvel = jax.random.uniform(k[5], (n, 2), minval=-2.0, maxval=2.0)
    world = st.world.replace(pos=pos, vel=vel, body=body, ball_pos=ball, ball_vel=bvel)
    return env, params, st.replace(world=world)


def test_module_gives_the_agent2d_defenders_commands(states_3v3):
    env, params, states = states_3v3
    lay = env.layout
    slots = field_defenders(lay)

    def both(st):
        ctx = sk.SkillContext.create(st.world, params, lay, st.npc_memory)
        a = [npc.agent2d_defender(ctx, i) for i in slots]
        b = [npc.agent2d_defender_module(ctx, i) for i in slots]
        return a, b

    a, b = jax.jit(jax.vmap(both))(states)
    classes = []
    for ca, (cb, b1, _b2) in zip(a, b):
        for f in ("kind", "power", "angle"):
            np.testing.assert_array_equal(np.asarray(getattr(ca, f)), np.asarray(getattr(cb, f)))
        classes.append(np.asarray(b1))
    seen = set(np.unique(np.concatenate(classes)).tolist())
    assert {dm.HANDOVER, dm.INTERCEPT, dm.POSITION} <= seen, seen  # the comparison covered the main branches
    assert dm.DASH not in seen  # agent2d has no dash in place


def test_expert_decisions_on_hand_built_parts():
    t, f = jnp.asarray(True), jnp.asarray(False)
    cmd = sk.cmd_none(False, jnp.float32)

    def parts(needed, tackle_ok, icpt, arrived):
        return sk.high_level.MoveParts(needed, tackle_ok, needed & tackle_ok, icpt, arrived, cmd, cmd, cmd, cmd, jnp.float32(100.0))

    cases = [
        ((t, t, t, f), (dm.HANDOVER, dm.PRESS)),  # Bhv_BasicMove tackles first, even where it could intercept
        ((t, f, f, f), (dm.HANDOVER, dm.OTHER)),  # an opponent has the ball, no tackle, not intercepting: hold the position
        ((t, f, t, f), (dm.INTERCEPT, dm.OTHER)),
        ((f, t, t, f), (dm.INTERCEPT, dm.PRESS)),  # the tackle is possible but not needed: block 2 would press
        ((f, f, f, t), (dm.TURN, dm.OTHER)),
        ((f, f, f, f), (dm.POSITION, dm.OTHER)),
    ]
    for args, want in cases:
        got = dm.expert_decisions(parts(*args))
        assert (int(got[0]), int(got[1])) == want, (args, got, want)


# slow (~1.2 min); the bit-for-bit module test stays in the default run
@pytest.mark.slow
def test_a_deployed_module_replaces_the_decisions(states_3v3):
    env, params, states = states_3v3
    lay = env.layout
    seen = {}

    def always_intercept(mp, feats, b1, b2):
        seen["shape"] = feats.shape
        return jnp.int32(dm.INTERCEPT) + 0 * mp, b2

    hooks.register_defense_module("test.always_intercept", always_intercept, overwrite=True)
    env2, p2 = recording_env("3v3", defense_module="test.always_intercept")  # the env takes it by name
    assert env2.defense_module is always_intercept
    p2 = p2.replace(defense_module_params=jnp.int32(0))
    slots = field_defenders(lay)

    def run(st):
        ctx = sk.SkillContext.create(st.world, params, lay, st.npc_memory)
        cmds, _, dec = npc.npc_commands(st, p2, lay, module=always_intercept, decisions=True)
        _, _, dec0 = npc.npc_commands(st, params, lay, decisions=True)
        want = [sk.intercept(ctx, i) for i in slots]
        return cmds, dec, dec0, want, ctx.kickable

    cmds, dec, dec0, want, kickable = jax.jit(jax.vmap(run))(jax.tree.map(lambda x: x[:64], states))
    for j, i in enumerate(slots):
        off = ~np.asarray(kickable[:, i])
        for f in ("kind", "power", "angle"):
            np.testing.assert_array_equal(np.asarray(getattr(cmds, f))[off, i], np.asarray(getattr(want[j], f))[off])
    assert seen["shape"] == (feature_count(lay),)
    np.testing.assert_array_equal(np.asarray(dec), np.asarray(dec0))  # the recorded decisions stay the expert's
    others = [s for s in range(lay.num_players) if s not in slots]
    assert (np.asarray(dec0)[:, others] == -1).all()  # the goalie and the offense have no module
    assert (np.asarray(dec0)[:, slots] >= 0).any()


def test_unknown_module_is_refused():
    with pytest.raises(ValueError, match="unknown defense_module 'nope'"):
        recording_env("3v3", defense_module="nope")


def test_features(states_3v3):
    env, params, states = states_3v3
    lay = env.layout
    st = jax.tree.map(lambda x: x[0], states)
    i = field_defenders(lay)[0]
    f = defender_features(st.world, lay, i)
    assert f.shape == (feature_count(lay),) == (len(feature_names(lay)),)
    # the holder's relative position: the defense frame is the server's rotated by 180 degrees
    off = np.asarray(lay.offense_slots)
    h = off[np.argmin(np.linalg.norm(np.asarray(st.world.pos)[off] - np.asarray(st.world.ball_pos), axis=-1))]
    rel = -(np.asarray(st.world.pos[h]) - np.asarray(st.world.pos[i])) / 20.0
    np.testing.assert_allclose(np.asarray(f[-8:-6]), rel, rtol=1e-6)
    np.testing.assert_allclose(np.asarray(f[-4:-2]), -np.asarray(st.world.ball_vel), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(f[-2:]), -np.asarray(st.world.vel[i]), rtol=1e-6)
