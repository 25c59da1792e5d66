"""The multi-device path on CPU: a batch split over 2 devices gives the 1-device results.

Every check runs in a process with exactly 2 CPU devices: this one when it has them (``import
jaxsoccer`` splits the CPU into one device per core), else a subprocess started with
``XLA_FLAGS=--xla_force_host_platform_device_count=2`` (so a 1-core CI machine tests it too)."""

import os
import re
import subprocess
import sys

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import jaxsoccer  # noqa: E402
from jaxsoccer.algos import config as C  # noqa: E402
from jaxsoccer.algos.loop import make_train  # noqa: E402
from jaxsoccer.util import parallel  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SMOKE = os.path.join(HERE, "..", "configs", "smoke_probe.yaml")


def _on_two_devices(check):
    if jax.local_device_count() == 2 and jax.default_backend() == "cpu":
        check()
        return
    flags = re.sub(r"--xla_force_host_platform_device_count=\S+", "", os.environ.get("XLA_FLAGS", ""))
    env = dict(os.environ, JAX_PLATFORMS="cpu", XLA_FLAGS=(flags + " --xla_force_host_platform_device_count=2").strip())
    code = f"import sys; sys.path.insert(0, {HERE!r}); import test_parallel as t; t.{check.__name__}()"
    p = subprocess.run([sys.executable, "-c", code], cwd=os.path.dirname(HERE), env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-5000:]


def _assert_trees(a, b, exact=True):
    la, lb = jax.tree_util.tree_leaves_with_path(a), jax.tree_util.tree_leaves(b)
    assert len(la) == len(lb)
    for (path, x), y in zip(la, lb):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape and x.dtype == y.dtype, jax.tree_util.keystr(path)
        if exact or not np.issubdtype(x.dtype, np.floating):
            np.testing.assert_array_equal(x, y, err_msg=jax.tree_util.keystr(path))
        else:
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6, err_msg=jax.tree_util.keystr(path))


def _spans_two_devices(tree):
    return all(len(x.sharding.device_set) == 2 for x in jax.tree_util.tree_leaves(tree))


# -- checks (each runs with exactly 2 CPU devices) ------------------------------------------------------
def check_env_rollout_bitwise():
    """1v1 (an attacker against a scripted goalie), 8 envs, 20 random-action steps: env states and
    observations on a 2-device mesh equal the 1-device mesh's bit for bit. (1v1 rather than 2v2:
    same code paths, a third of the compile time.)"""
    env, params = jaxsoccer.make("1v1")
    space = env.action_space(params)

    def roll(keys):
        def one(key):
            k0, key = jax.random.split(key)
            _, state = env.reset(k0, params)

            def body(c, _):
                state, key = c
                key, ka, ks = jax.random.split(key, 3)
                obs, state, *_ = env.step(ks, state, space.sample(ka), params)
                return (state, key), obs

            (state, _), obs = jax.lax.scan(body, (state, key), None, length=20)
            return state, obs

        return jax.vmap(one)(keys)

    devs = jax.local_devices()
    keys = jax.random.split(jax.random.PRNGKey(0), 8)
    two = parallel.shard_batched(roll, parallel.batch_mesh(devs[:2])).sharded(keys)
    one = parallel.shard_batched(roll, parallel.batch_mesh(devs[:1])).sharded(keys)
    assert _spans_two_devices(two)
    assert two[1].shape[:2] == (8, 20)
    _assert_trees(two, one)


def _trainer(seeds, sweep=False):
    sets = ["train.total_env_steps=800", f"train.seeds={seeds}"]  # one chunk, updates from step 128
    if sweep:
        sets.append("train.sweep={algo.lr: [0.003, 0.0003]}")
    tr = make_train(C.load_config(SMOKE, sets))
    return tr, tr.grid()[1]


def check_training_split_over_seeds():
    """2 seeds split over 2 devices: the training run (runner, metrics) equals the 1-device
    program's (bit for bit so far; the assertion allows float rounding)."""
    tr, hp = _trainer(2)
    keys = jax.random.split(jax.random.PRNGKey(3), 2)[None]  # (grid point, seed, 2)
    f = tr.batched("train", shard="auto")
    got = f(keys, hp, tr.env_params)
    assert f.batch_axis(keys, hp, tr.env_params) == "seeds" and _spans_two_devices(got)
    ref = tr.batched("train", shard="off")(keys, hp, tr.env_params)
    assert tr.batched("train", shard="off").batch_axis(keys, hp, tr.env_params) is None
    m = ref[1]
    assert int(m["updates"].sum()) > 0 and np.isfinite(m["loss"]).all()
    _assert_trees(got, ref, exact=False)


def check_training_split_over_points_and_envs():
    """One seed: a 2-point sweep splits the grid points; a single run (``shard="envs"``) splits
    the env axis of every env step (the greedy evaluation too). Both equal the 1-device program
    to float tolerance."""
    tr, hp = _trainer(1, sweep=True)
    keys = jnp.broadcast_to(jax.random.PRNGKey(4)[None, None], (2, 1, 2))
    ref = tr.batched("train", shard="off")(keys, hp, tr.env_params)
    f = tr.batched("train", shard="auto")
    _assert_trees(f(keys, hp, tr.env_params), ref, exact=False)
    assert f.batch_axis(keys, hp, tr.env_params) == "points"
    # one run: the first grid point alone, its env axis (8 envs) split
    first = lambda t: jax.tree_util.tree_map(lambda x: x[:1], t)
    k1, h1 = keys[:1], first(hp)
    f = tr.batched("train", shard="envs")
    runner, metrics = f(k1, h1, tr.env_params)
    assert f.batch_axis(k1, h1, tr.env_params) == "envs"
    _assert_trees((runner, metrics), first(ref), exact=False)
    pol = tr.batched("policy", shard="off")(runner)
    ev = {s: tr.batched("evaluate", shard=s, num_envs=8, max_steps=50)(pol, k1, tr.env_params) for s in ("envs", "off")}
    assert tr.batched("evaluate", shard="envs", num_envs=8, max_steps=50).batch_axis(pol, k1, tr.env_params) == "envs"
    _assert_trees(ev["envs"], ev["off"])


# -- tests ------------------------------------------------------------------------------------------------
def test_choose_batch_axis_and_setting(monkeypatch):
    assert parallel.choose_batch_axis(points=3, seeds=4, envs=8, ndev=2) == "seeds"
    assert parallel.choose_batch_axis(points=2, seeds=3, envs=8, ndev=2) == "points"
    assert parallel.choose_batch_axis(points=1, seeds=1, envs=8, ndev=2) == "envs"
    assert parallel.choose_batch_axis(points=1, seeds=3, envs=None, ndev=2) is None
    assert parallel.choose_batch_axis(points=1, seeds=3, envs=7, ndev=2) is None
    assert parallel.choose_batch_axis(points=4, seeds=4, envs=8, ndev=1) is None
    monkeypatch.setenv(parallel.SHARD_ENV, "0")
    assert parallel.shard_setting() == "off" and parallel.shard_setting(True) == "auto"
    monkeypatch.setenv(parallel.SHARD_ENV, "envs")
    assert parallel.shard_setting() == "envs" and parallel.shard_setting(False) == "off"
    monkeypatch.delenv(parallel.SHARD_ENV)
    assert parallel.shard_setting() == "auto"
    with pytest.raises(ValueError, match="JAXSOCCER_SHARD"):
        parallel.shard_setting("sideways")


# slow; the default run keeps the two-device training checks of this file
@pytest.mark.slow
def test_env_rollout_two_devices_bitwise():
    _on_two_devices(check_env_rollout_bitwise)


def test_training_two_devices_equals_one():
    _on_two_devices(check_training_split_over_seeds)


# slow (~45 s); the two-devices-equals-one training test stays in the default run
@pytest.mark.slow
def test_training_points_and_env_axis_split():
    _on_two_devices(check_training_split_over_points_and_envs)
