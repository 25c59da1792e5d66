"""The gymnasium adapters: gymnasium's env checker on the single env, the seeded rollout against the
pure-JAX one, and the vector env's contract (gymnasium has no checker for it): batched spaces,
same-step autoreset, the final_obs / _final_obs convention, deterministic seeding and equality
with a SyncVectorEnv of the single adapter.

Compiled functions are cached per env config inside the adapter module, so every test of a config
after the first reuses its programs. A representative subset of ids x action modes runs by
default; the full matrix is marked slow."""

import os
import warnings

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

import gymnasium as gym
import jax
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

from jaxsoccer.game.params import ACTION_MODES
from jaxsoccer.util.xla import compiler_options
from jaxsoccer.wrappers import gymnasium as jg
from jaxsoccer.wrappers.gymnasium import GYM_SCENARIOS, JaxSoccerGymEnv, JaxSoccerVectorEnv, gym_id

# the only checker warning left: HFO's parameterised actions keep HFO's units (power, degrees)
ALLOWED_WARNINGS = ("we recommend using a symmetric and normalized space",)


def _check(env):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=False)
    msgs = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    return [m for m in msgs if not any(a in m for a in ALLOWED_WARNINGS)]


DEFAULT_CHECKS = [("1v0", {}), ("1v0", {"actions": "low_level"}), ("1v0", {"obs": "pixels"})]
FULL_CHECKS = [(s, {"actions": a}) for s in GYM_SCENARIOS for a in ACTION_MODES] + [(s, {"obs": o}) for s in GYM_SCENARIOS for o in ("low_level", "pixels")]


@pytest.mark.parametrize("scenario,kw", DEFAULT_CHECKS, ids=[f"{s}-{kw}" for s, kw in DEFAULT_CHECKS])
def test_check_env_subset(scenario, kw):
    env = gym.make(gym_id(scenario), render_mode="rgb_array", **kw)
    assert _check(env.unwrapped) == []


@pytest.mark.slow
@pytest.mark.parametrize("scenario,kw", FULL_CHECKS, ids=[f"{s}-{kw}" for s, kw in FULL_CHECKS])
def test_check_env_full_matrix(scenario, kw):
    env = gym.make(gym_id(scenario), render_mode="rgb_array", **kw)
    assert _check(env.unwrapped) == []


def test_registered_ids_and_spaces():
    """Every id makes (no compile needed for the spaces); no max_episode_steps on top of HFO's
    frames-per-trial; HFO-1v0-v0 is discrete; make_vec gives the jitted vector env."""
    for name in GYM_SCENARIOS:
        spec = gym.spec(gym_id(name))
        assert spec.max_episode_steps is None
        env = gym.make(gym_id(name))
        u = env.unwrapped
        assert isinstance(u, JaxSoccerGymEnv) and u.scenario == name
        assert u.metadata == {"render_modes": ["rgb_array"], "render_fps": 10}
        assert isinstance(u.observation_space, gym.spaces.Box) and u.observation_space.dtype == np.float32
        assert not np.any(u.observation_space.low == u.observation_space.high)  # no degenerate bounds
        sp = u.action_space
        if name in ("empty_goal", "against_keeper"):
            assert isinstance(sp, gym.spaces.Tuple) and isinstance(sp.spaces[0], gym.spaces.Discrete)
            assert isinstance(sp.spaces[1], gym.spaces.Box)
        else:
            assert isinstance(sp, gym.spaces.Discrete)
    assert gym.make("jaxsoccer/HFO-1v0-v0").action_space == gym.spaces.Discrete(7)
    assert gym.make("jaxsoccer/HFO-1v0-v0", action_set="seed002").action_space == gym.spaces.Discrete(3)
    assert isinstance(gym.make("jaxsoccer/HFO-1v0-v0", actions="dash").action_space, gym.spaces.Box)
    px = gym.make("jaxsoccer/HFO-1v0-v0", obs="pixels").observation_space
    assert px == gym.spaces.Box(0, 255, (84, 84), np.uint8)
    vec = gym.make_vec("jaxsoccer/HFO-1v1-v0", num_envs=3)
    assert isinstance(vec, JaxSoccerVectorEnv) and vec.num_envs == 3


def test_bad_arguments():
    with pytest.raises(ValueError, match="render_mode"):
        JaxSoccerGymEnv("1v0", render_mode="human")
    with pytest.raises(ValueError, match="num_envs"):
        JaxSoccerVectorEnv("1v0", num_envs=0)
    with pytest.raises(ValueError, match="unknown scenario"):
        JaxSoccerGymEnv("9v9")


def test_bad_actions_raise_value_errors():
    env = JaxSoccerGymEnv("1v0")
    env.reset(seed=0)
    for bad in (7, -1, 1.5, [0, 1]):
        with pytest.raises(ValueError):
            env.step(bad)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"state": None})
    with pytest.raises(RuntimeError, match="reset"):
        JaxSoccerGymEnv("1v0").step(0)


def _pure_rollout(env, params, seed, actions):
    """The same episode driven directly by the functional env and the documented key chain."""
    opts = compiler_options() or None
    key = jg.initial_key(seed)
    key, k = jax.random.split(key)
    obs0, st = jax.jit(env.reset, compiler_options=opts)(k, params)

    def body(c, a):
        key, st = c
        key, k = jax.random.split(key)
        obs, st, r, term, trunc, info = env.step_env(k, st, a[None], params)
        return (key, st), (obs[0], r[0], term, trunc, info["status"])

    run = jax.jit(lambda c, a: jax.lax.scan(body, c, a), compiler_options=opts)
    _, out = run((key, st), jax.numpy.asarray(actions, jax.numpy.int32))
    return np.asarray(obs0[0]), jax.device_get(out)


def test_seeded_rollout_equals_pure_jax():
    genv = JaxSoccerGymEnv("1v0", frames_per_trial=30)
    acts = np.random.default_rng(0).integers(0, genv.action_space.n, 60)
    obs, info = genv.reset(seed=11)
    assert info["status"] == 0 and isinstance(info["last_action_ok"], bool)
    got = []
    for a in acts:
        o, r, term, trunc, info = genv.step(int(a))
        assert isinstance(r, float) and type(term) is bool and type(trunc) is bool
        got.append((o, r, term, trunc, info["status"]))
        if term or trunc:
            break
    obs0, (p_obs, p_r, p_term, p_trunc, p_status) = _pure_rollout(genv.env, genv.params, 11, acts)
    np.testing.assert_allclose(obs, obs0, rtol=1e-6, atol=1e-6)
    n = len(got)
    assert got[-1][2] or got[-1][3]  # the episode ended (time limit 30 at the latest)
    np.testing.assert_allclose(np.stack([g[0] for g in got]), p_obs[:n], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose([g[1] for g in got], p_r[:n], rtol=1e-5, atol=1e-6)
    assert [g[2] for g in got] == list(p_term[:n]) and [g[3] for g in got] == list(p_trunc[:n])
    assert [g[4] for g in got] == list(p_status[:n])
    # same seed, same episode; another seed, another one
    again = genv.reset(seed=11)[0]
    np.testing.assert_array_equal(again, obs)
    assert not np.array_equal(genv.reset(seed=12)[0], obs)


def test_render_rgb_array_and_fresh_objects():
    env = JaxSoccerGymEnv("1v0", render_mode="rgb_array")
    o1, _ = env.reset(seed=1)
    o2, _ = env.reset(seed=1)
    assert o1 is not o2 and np.array_equal(o1, o2)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert JaxSoccerGymEnv("1v0").render() is None  # no render_mode: a warning, no frame


# ---------------------------------------------------------------------------------------------
# the vector env
# ---------------------------------------------------------------------------------------------
N = 3
VKW = {"frames_per_trial": 25}  # short trials: truncations and resets within a few dozen steps


def _sync(n=N, **kw):
    return SyncVectorEnv([lambda: JaxSoccerGymEnv("1v0", **kw) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP)


def test_vector_spaces_and_metadata():
    vec = JaxSoccerVectorEnv("1v0", num_envs=N)
    single = JaxSoccerGymEnv("1v0")
    assert vec.single_observation_space == single.observation_space
    assert vec.single_action_space == single.action_space
    assert vec.observation_space == batch_space(single.observation_space, N)
    assert vec.action_space == batch_space(single.action_space, N)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert vec.metadata["autoreset_mode"] == _sync().metadata["autoreset_mode"]
    p = JaxSoccerVectorEnv("1v0", num_envs=2, actions="low_level")
    assert p.action_space == batch_space(JaxSoccerGymEnv("1v0", actions="low_level").action_space, 2)


def _assert_infos_equal(a, b, path="infos"):
    assert set(a) == set(b), (path, set(a) ^ set(b))
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, dict):
            _assert_infos_equal(x, y, f"{path}.{k}")
        elif k == "final_obs":
            assert x.dtype == object and y.dtype == object
            for u, v in zip(x, y):
                assert (u is None) == (v is None)
                if u is not None:
                    np.testing.assert_allclose(u, v, rtol=1e-5, atol=1e-5)
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, (path, k, x.dtype, y.dtype, x.shape, y.shape)
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6, err_msg=f"{path}.{k}")


# slow (~45 s); check_env and the seeded single-env rollout stay in the default run
@pytest.mark.slow
def test_vector_rollout_equals_sync_vector_env():
    vec, sync = JaxSoccerVectorEnv("1v0", num_envs=N, **VKW), _sync(**VKW)
    o1, i1 = vec.reset(seed=3)
    o2, i2 = sync.reset(seed=3)
    np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6)
    _assert_infos_equal(i1, i2)
    rng = np.random.default_rng(0)
    ends = 0
    for _t in range(60):
        a = rng.integers(0, 7, N)
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert x.dtype == y.dtype and x.shape == y.shape
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-5)
        _assert_infos_equal(r1[4], r2[4])
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= N  # every env went through at least one autoreset


def test_vector_final_obs_convention():
    vec = JaxSoccerVectorEnv("1v0", num_envs=N, **VKW)
    obs, _ = vec.reset(seed=0)
    seen = False
    for _t in range(30):
        obs, r, term, trunc, infos = vec.step(np.zeros(N, np.int64))
        done = term | trunc
        if not done.any():
            assert "final_obs" not in infos and "_final_obs" not in infos and "final_info" not in infos
            continue
        seen = True
        fo, mask = infos["final_obs"], infos["_final_obs"]
        assert fo.dtype == object and fo.shape == (N,) and mask.dtype == np.bool_
        np.testing.assert_array_equal(mask, done)
        np.testing.assert_array_equal(infos["_final_info"], done)
        for i in range(N):
            if done[i]:
                assert fo[i].shape == vec.single_observation_space.shape and fo[i] in vec.single_observation_space
                assert not np.array_equal(fo[i], obs[i])  # the returned obs is the next episode's first
                assert infos["status"][i] == 0 and infos["final_info"]["status"][i] != 0
            else:
                assert fo[i] is None
        assert np.all(trunc[done] | term[done])
    assert seen


def test_vector_reset_seeding():
    vec = JaxSoccerVectorEnv("1v0", num_envs=N)
    a, _ = vec.reset(seed=42)
    b, _ = vec.reset(seed=42)
    np.testing.assert_array_equal(a, b)
    c, _ = vec.reset(seed=[42, 43, 44])
    np.testing.assert_array_equal(a, c)  # int seed s means s + i for env i
    d, _ = vec.reset(seed=7)
    assert not np.array_equal(a, d)
    assert not np.array_equal(d[0], d[1])  # envs differ from each other
    e, _ = vec.reset()  # unseeded: continues each env's key chain
    assert not np.array_equal(d, e)
    # partial reset: only the masked env changes
    mask = np.array([False, True, False])
    f, info = vec.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(f[~mask], e[~mask])
    np.testing.assert_array_equal(info["_status"], mask)
    with pytest.raises(ValueError, match="one seed per env"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError):
        vec.step(np.zeros(N + 1, np.int64))
    with pytest.raises(ValueError):
        vec.step(np.full(N, 99))
