"""The environment API contract: every scenario x action mode jits reset/step with shapes matching
the spaces and fixed info keys; terminal semantics and autoreset; determinism; vmap; bad input.

A representative subset runs by default; the full matrix is marked slow."""

import functools

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer import physics as ph
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_TIME

INFO_KEYS = {
    "status",
    "final_obs",
    "action_mask",
    "final_action_mask",
    "last_action_ok",
    "reward_terms",
    "episode_stats",
    "invalid_actions",
    "frame_limit",
    "untouched_limit",
    "defense_decisions",
}
STAT_KEYS = {"length", "goals", "passes", "assists", "team_goals", "last_touch", "goals_per_player"}

DEFAULT = [
    ("1v0", "high_level", "high_level"),
    ("1v1", "high_level", "low_level"),
    ("2v2", "low_level", "high_level"),
    ("defense_1v2", "high_level", "high_level"),
]
FULL = [
    (s, o, a)
    for s in ("1v0", "1v1", "1v2", "2v1", "2v2", "3v3", "4v5", "defense_1v2", "defense_2v2")
    for o in ("high_level", "low_level")
    for a in ("high_level", "mid_level", "low_level", "dash", "move_kick")
]

_CACHE = {}


def compiled(scenario, obs, actions):
    """Module-level cache: one compiled reset/step per (scenario, obs, action mode)."""
    k = (scenario, obs, actions)
    if k not in _CACHE:
        env, params = jaxsoccer.make(scenario, obs=obs, actions=actions)

        def step(key, state, action, params, _env=env):
            return _env.step(key, state, action, params)

        step.__name__ = f"step_{scenario}_{obs}_{actions}"  # chex counts traces per (stack, source, name)

        _CACHE[k] = (env, params, jax.jit(env.reset), jax.jit(chex.assert_max_traces(step, n=1)))
    return _CACHE[k]


def sample_action(env, params, key, state):
    space = env.action_space(params)
    if env.action_spec.mode == "high_level":
        return space.sample(key, mask=env.action_mask(state))
    return space.sample(key)


def _contract(scenario, obs, actions, steps=6):
    env, params, reset, step = compiled(scenario, obs, actions)
    key = jax.random.PRNGKey(0)
    o, s = reset(key, params)
    osp = env.observation_space(params)
    assert o.shape == osp.shape and o.dtype == jnp.float32
    assert bool(osp.contains(o)), (o.min(), o.max())
    for _t in range(steps):
        key, ka, ks = jax.random.split(key, 3)
        a = sample_action(env, params, ka, s)
        o, s, r, term, trunc, info = step(ks, s, a, params)
        assert set(info) == INFO_KEYS and set(info["episode_stats"]) == STAT_KEYS
        assert o.shape == osp.shape and info["final_obs"].shape == osp.shape
        assert bool(osp.contains(o))
        assert r.shape == (env.num_agents,) and r.dtype == jnp.float32
        assert term.shape == () and trunc.shape == () and term.dtype == bool
        assert info["action_mask"].shape == (env.num_agents, env.action_spec.num_discrete)
        assert np.all(np.isfinite(np.asarray(o)))


@pytest.mark.parametrize("scenario,obs,actions", DEFAULT)
def test_contract_default(scenario, obs, actions):
    _contract(scenario, obs, actions)


@pytest.mark.slow
@pytest.mark.parametrize("scenario,obs,actions", FULL)
def test_contract_full_matrix(scenario, obs, actions):
    _contract(scenario, obs, actions, steps=3)


def test_all_registered_scenarios_build():
    for name in jaxsoccer.registered():
        if name.startswith("probe/") or name == "ole":
            continue  # the learners' probe MDPs and seed 000's offline env (recorded data: test_ole.py) are not games
        env, params = jaxsoccer.make(name)
        assert env.num_agents >= 1 and env.observation_space(params).shape[0] == env.num_agents


def _goal_state(env, params, s):
    """Put the ball just in front of the goal moving in at 2.5 m/cycle (all players far away)."""
    w = s.world
    far = jnp.stack([jnp.full((w.num_players,), 10.0), jnp.linspace(-30, 30, w.num_players)], -1)
    w = ph.place(w, far, ball_pos=jnp.array([51.0, 0.0]), ball_vel=jnp.array([2.5, 0.0]))
    return s.replace(world=w, ball_prev=w.ball_pos)


def test_goal_terminates_and_autoresets_with_final_obs():
    env, params, reset, step = compiled("1v0", "high_level", "high_level")
    o0, s = reset(jax.random.PRNGKey(1), params)
    s = _goal_state(env, params, s)
    noop = jnp.asarray([env.action_spec.table.index((13, 0))], jnp.int32)  # NOOP
    o, s2, r, term, trunc, info = step(jax.random.PRNGKey(2), s, noop, params)
    assert int(info["status"]) == GOAL and bool(term) and not bool(trunc)
    assert float(r[0]) == 1.0  # HFO offense reward
    assert not np.allclose(np.asarray(info["final_obs"]), np.asarray(o))  # final obs differs from the reset obs
    assert int(s2.trial_time) == 0 and int(s2.trials) == int(s.trials) + 1
    assert int(info["episode_stats"]["goals"][0]) == 0  # the agent never held the ball
    # step_env never resets (step hands it the first half of its key)
    k_step = jax.random.split(jax.random.PRNGKey(2))[0]
    o3, s3, *_ = jax.jit(env.step_env)(k_step, s, noop, params)
    assert int(s3.trial_time) == int(s.trial_time) + 1
    np.testing.assert_allclose(np.asarray(o3), np.asarray(info["final_obs"]))


def test_time_limit_truncates_only():
    env, params = jaxsoccer.make("1v0", frames_per_trial=5, untouched_time=-1)
    o, s = env.reset(jax.random.PRNGKey(0), params)
    step = jax.jit(env.step)
    noop = jnp.asarray([env.action_spec.table.index((13, 0))], jnp.int32)
    seen = []
    for t in range(7):
        o, s, r, term, trunc, info = step(jax.random.PRNGKey(t), s, noop, params)
        seen.append((int(info["status"]), bool(term), bool(trunc)))
    assert seen[5] == (OUT_OF_TIME, False, True) and all(x == (IN_GAME, False, False) for x in seen[:5])


@functools.lru_cache(maxsize=None)
def _env_1v0_jitted():
    env, _ = jaxsoccer.make("1v0")
    return env, jax.jit(env.step)


def _noop_until_out_of_time(frames, untouched, cycles):
    env, step = _env_1v0_jitted()  # one compile: the limits are traced parameters
    params = env.default_params(frames_per_trial=frames, untouched_time=untouched)
    o, s = env.reset(jax.random.PRNGKey(0), params)
    noop = jnp.asarray([env.action_spec.table.index((13, 0))], jnp.int32)
    for t in range(cycles):
        touched_before = int(s.untouched)
        o, s, r, term, trunc, info = step(jax.random.PRNGKey(t), s, noop, params)
        flags = (bool(info["frame_limit"]), bool(info["untouched_limit"]))
        if bool(trunc):
            return t, touched_before, flags
        assert flags == (False, False), t
    raise AssertionError("no OUT_OF_TIME")


def test_out_of_time_says_which_rule_ended_the_trial():
    # the untouched-ball rule alone (no frame limit): the ball is left alone for more than 3 cycles
    t, before, flags = _noop_until_out_of_time(-1, 3, 50)
    assert before == 4 and flags == (False, True), (t, before, flags)
    # the frame limit alone
    t, before, flags = _noop_until_out_of_time(5, -1, 10)
    assert t == 5 and before == 5 and flags == (True, False)
    # both rules on the same cycle (the ball untouched all along): counted as the frame limit
    t, before, flags = _noop_until_out_of_time(5, 4, 10)
    assert t == 5 and before == 5 and flags == (True, False)


def test_action_repeat_holds_the_action_and_stops_at_the_trial_end():
    """action_repeat = 3: one step is three cycles of the same action with the step key split in
    three; rewards (and reward terms) sum over the cycles; a trial that ends on the second cycle
    ends the step there (its state, status and final observation)."""
    env3, _ = jaxsoccer.make("1v0", action_repeat=3, reward="seed002")
    env1, _ = jaxsoccer.make("1v0", reward="seed002")
    repeat, cycle = jax.jit(env3.step_env), jax.jit(env1.step_env)  # the time limit is a traced parameter
    for frames, cycles in ((50, 3), (1, 2)):  # frames_per_trial = F ends the trial on cycle F + 1
        params = env1.default_params(frames_per_trial=frames, untouched_time=-1)
        _, s = env1.reset(jax.random.PRNGKey(3), params)
        move = jnp.asarray([env1.action_spec.table.index((8, 0))], jnp.int32)  # MOVE
        o3, s3, r3, t3, tr3, i3 = repeat(jax.random.PRNGKey(4), s, move, params)
        st, total, terms = s, 0.0, None
        for k in jax.random.split(jax.random.PRNGKey(4), 3)[:cycles]:
            o1, st, r1, t1, tr1, i1 = cycle(k, st, move, params)
            total = total + r1
            terms = i1["reward_terms"] if terms is None else jax.tree.map(jnp.add, terms, i1["reward_terms"])
        chex.assert_trees_all_close((o3, s3, t3, tr3, i3["status"], i3["final_obs"]), (o1, st, t1, tr1, i1["status"], i1["final_obs"]), atol=1e-5)
        np.testing.assert_allclose(np.asarray(r3), np.asarray(total), rtol=1e-6)
        chex.assert_trees_all_close(i3["reward_terms"], terms, rtol=1e-6)
        assert int(s3.stats.length) == int(s.stats.length) + cycles
        assert bool(tr3) == (cycles == 2)
    with pytest.raises(ValueError, match="action_repeat = 0"):
        jaxsoccer.make("1v0", action_repeat=0)


def test_determinism_and_spawn_variety():
    env, params, reset, step = compiled("2v2", "low_level", "high_level")

    def roll(seed):
        key = jax.random.PRNGKey(seed)
        o, s = reset(key, params)
        traj = [o]
        for _t in range(5):
            key, ka, ks = jax.random.split(key, 3)
            o, s, *_ = step(ks, s, sample_action(env, params, ka, s), params)
            traj.append(o)
        return np.stack([np.asarray(x) for x in traj])

    a, b, c = roll(3), roll(3), roll(4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a[0], c[0])


# slow (a compile of its own); the vmapped high-level step is run by the contract, gymnasium and example tests
@pytest.mark.slow
def test_vmap_1024_envs():
    env, params, _, _ = compiled("1v1", "high_level", "high_level")
    keys = jax.random.split(jax.random.PRNGKey(0), 1024)
    o, s = jax.jit(jax.vmap(env.reset, in_axes=(0, None)))(keys, params)
    a = jnp.zeros((1024, 1), jnp.int32)
    o2, s2, r, term, trunc, info = jax.jit(jax.vmap(env.step, in_axes=(0, 0, 0, None)))(keys, s, a, params)
    assert o2.shape == (1024, 1, o.shape[-1]) and r.shape == (1024, 1) and term.shape == (1024,)
    assert np.all(np.isfinite(np.asarray(o2)))


def test_bad_input_errors():
    with pytest.raises(ValueError, match="unknown scenario 'nope'"):
        jaxsoccer.make("nope")
    with pytest.raises(ValueError, match="offense players .*= 11; HFO allows 1..10"):
        jaxsoccer.make("1v1", offense_npcs=10)
    with pytest.raises(ValueError, match="defense players .*= 12; HFO allows 0..11"):
        jaxsoccer.make("1v1", defense_npcs=12)
    with pytest.raises(ValueError, match="obs = 'rgb'"):
        jaxsoccer.make("1v1", obs="rgb")
    with pytest.raises(ValueError, match="unknown parameter"):
        jaxsoccer.make("1v1", not_a_param=3)
    with pytest.raises(ValueError, match="ball_x_min"):
        jaxsoccer.make("1v1", ball_x_min=1.5)
    env, params = jaxsoccer.make("1v0")
    o, s = env.reset(jax.random.PRNGKey(0), params)
    n = env.action_spec.num_discrete
    with pytest.raises(ValueError, match=f"out of range; allowed 0..{n - 1}"):
        env.step(jax.random.PRNGKey(0), s, jnp.asarray([n]), params)
    with pytest.raises(ValueError, match="shape"):
        env.step(jax.random.PRNGKey(0), s, jnp.asarray([0, 1]), params)
    envl, pl = jaxsoccer.make("1v0", actions="low_level")
    ol, sl = envl.reset(jax.random.PRNGKey(0), pl)
    with pytest.raises(ValueError, match="expected \\(1,\\) and \\(1, 6\\)"):
        envl.step(jax.random.PRNGKey(0), sl, (jnp.zeros(1, jnp.int32), jnp.zeros((1, 5))), pl)


def test_hfo_facade_runs_an_agent_loop():
    from jaxsoccer import hfo

    h = hfo.HFOEnvironment("1v1", trials=2)
    h.connectToServer(hfo.HIGH_LEVEL_FEATURE_SET, team_name="base_left")
    assert h.getStateSize() == 15 and h.getUnum() == 11 and h.getNumOpponents() == 1 and h.getNumTeammates() == 0
    status, steps = hfo.IN_GAME, 0
    while status != hfo.SERVER_DOWN and steps < 3000:
        f = h.getState()
        if f[5] > 0:
            h.act(hfo.SHOOT)
        else:
            h.act(hfo.MOVE)
        status = h.step()
        steps += 1
    assert status == hfo.SERVER_DOWN and h.statusToString(hfo.GOAL) == "Goal"
    with pytest.raises(ValueError, match="Dash takes 2 parameter"):
        h.act(hfo.DASH, 10.0)
