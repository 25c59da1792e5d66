"""Fuzzing the env with hostile actions (issue 15): every scenario and every action mode, stepped
under ``jit`` and ``vmap`` with random, extreme and non-finite actions drawn by hypothesis. The
state, the observations and the rewards stay finite, and exactly the malformed actions are flagged
in ``info["invalid_actions"]``.

One compiled program per case; hypothesis varies only the arrays fed to it. The default run fuzzes
two cheap cases; ``-m slow`` fuzzes all of them."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import jaxsoccer
from jaxsoccer.game import actions as act
from jaxsoccer.game.scenarios import SCENARIOS

GAMES, STEPS = 4, 12

# every scenario in its own action mode, and every action mode on a scenario with scripted players
CASES = [(name, {}) for name in SCENARIOS] + [("2v2", {"actions": mode}) for mode in ("mid_level", "low_level", "dash", "move_kick", "any")]
CHEAP = {("1v0", "dash"), ("empty_goal", "")}


def _case_id(case):
    name, kw = case
    return name + ("/" + kw["actions"] if kw else "")


def _param(case):
    key = (case[0], case[1].get("actions", ""))
    return pytest.param(case, id=_case_id(case), marks=() if key in CHEAP else pytest.mark.slow)


PARAMS = [_param(c) for c in CASES] + [_param(("1v0", {"actions": "dash"}))]

# floats a hostile caller sends: non-finite, huge, tiny, and ordinary values
FLOATS = st.one_of(
    st.sampled_from([float(np.float32(v)) for v in ("nan", "inf", "-inf", 3.0e38, -3.0e38, 1e-30, 0.0, -0.0)]),
    st.floats(-400.0, 400.0, width=32),
)
INTS = st.one_of(st.sampled_from([-(2**31), -1, 0, 1, 2, 3, 4, 5, 99, 2**31 - 1]), st.integers(-20, 40))


@functools.lru_cache(maxsize=None)
def _compiled(name, mode):
    kw = {"actions": mode} if mode else {}
    env, params = jaxsoccer.make(name, **kw)
    template = jax.eval_shape(env.action_space(params).sample, jax.random.PRNGKey(0))

    def run(key, actions):
        _, state = env.reset(key, params)

        def body(state, xs):
            k, a = xs
            obs, state, reward, term, trunc, info = env.step(k, state, a, params)
            floats = [x for x in jax.tree.leaves(state) if jnp.issubdtype(x.dtype, jnp.floating)]
            finite = jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in floats + [obs.astype(jnp.float32), reward]]))
            return state, (finite, info["invalid_actions"], act.sanitise(env.action_spec, a)[1])

        return jax.lax.scan(body, state, (jax.random.split(key, STEPS), actions))[1]

    return env, template, jax.jit(jax.vmap(run))


def _actions(draw, template):
    """Arrays shaped (games, steps) + each leaf of one action, hostile values included."""

    def leaf(s):
        shape = (GAMES, STEPS) + tuple(s.shape)
        if jnp.issubdtype(s.dtype, jnp.integer):
            return draw(hnp.arrays(np.int32, shape, elements=INTS))
        return draw(hnp.arrays(np.float32, shape, elements=FLOATS))

    return jax.tree.map(leaf, template)


@pytest.mark.parametrize("case", PARAMS)
def test_hostile_actions_never_reach_the_state(case):
    name, kw = case
    env, template, run = _compiled(name, kw.get("actions", ""))

    @settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(st.data(), st.integers(0, 2**31 - 1))
    def check(data, seed):
        actions = _actions(data.draw, template)
        finite, flagged, malformed = run(jax.random.split(jax.random.PRNGKey(seed), GAMES), actions)
        assert bool(jnp.all(finite)), f"{_case_id(case)}: a hostile action made the state, an observation or a reward non-finite"
        np.testing.assert_array_equal(flagged, malformed)

    check()
