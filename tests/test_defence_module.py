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
    """Mid-game states of scripted 3v3 trials (16 games x 40 cycles)."""
    env, params = recording_env("3v3")
    _, st = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.PRNGKey(3), 16), params)
    step = jax.jit(jax.vmap(lambda k, s: env.step(k, s, jnp.zeros((0,), jnp.int32), params)[1]))
    out = []
    for t in range(40):
        st = step(jax.random.split(jax.random.PRNGKey(100 + t), 16), st)
        out.append(st)
    return env, params, jax.tree.map(lambda *x: jnp.concatenate(x), *out)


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


def test_a_deployed_module_replaces_the_decisions(states_3v3):
    env, params, states = states_3v3
    lay = env.layout
    st = jax.tree.map(lambda x: x[5], states)
    ctx = sk.SkillContext.create(st.world, params, lay, st.npc_memory)
    i = field_defenders(lay)[0]
    seen = {}

    def always_intercept(mp, feats, b1, b2):
        seen["shape"] = feats.shape
        return jnp.int32(dm.INTERCEPT) + 0 * mp, b2

    hooks.register_defense_module("test.always_intercept", always_intercept, overwrite=True)
    env2, p2 = recording_env("3v3", defense_module="test.always_intercept")
    p2 = p2.replace(defense_module_params=jnp.int32(0))
    cmds, _, dec = npc.npc_commands(st, p2, lay, defense_style="agent2d", module=hooks.get("defense_module", "test.always_intercept"), decisions=True)
    want = sk.intercept(ctx, i)
    if not bool(ctx.kickable[i]):
        assert int(cmds.kind[i]) == int(want.kind) and float(cmds.power[i]) == float(want.power) and float(cmds.angle[i]) == float(want.angle)
    assert seen["shape"] == (feature_count(lay),)
    # the recorded decisions stay the expert's
    _, _, dec0 = npc.npc_commands(st, params, lay, decisions=True)
    np.testing.assert_array_equal(np.asarray(dec), np.asarray(dec0))
    # the env takes it by name
    obs, s0 = env2.reset(jax.random.PRNGKey(0), p2)
    out = jax.jit(env2.step)(jax.random.PRNGKey(1), s0, jnp.zeros((0,), jnp.int32), p2)
    assert out[5]["defense_decisions"].shape == (lay.num_players, 2)


def test_unknown_module_is_refused():
    with pytest.raises(ValueError, match="unknown defense_module 'nope'"):
        recording_env("3v3", defense_module="nope")


def test_features_and_info_rows(states_3v3):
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
    np.testing.assert_allclose(np.asarray(f[-4:-2]), rel, rtol=1e-6)
    out = jax.jit(env.step)(jax.random.PRNGKey(1), st, jnp.zeros((0,), jnp.int32), params)
    dec = np.asarray(out[5]["defense_decisions"])
    others = [s for s in range(lay.num_players) if s not in field_defenders(lay)]
    assert (dec[others] == -1).all()  # the goalie and the offense have no module
