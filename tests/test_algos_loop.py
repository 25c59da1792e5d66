"""The compiled training loop: determinism, seeds, resume == uninterrupted, no re-compilation
across chunks, scan == chunk loop, sweeps, success replay and frame stacks inside the loop."""

import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer.algos import buffer as B
from jaxsoccer.algos import config as C
from jaxsoccer.algos.loop import make_train
from jaxsoccer.evaluate import zeros_like_shapes
from jaxsoccer.util import checkpoint

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

SMOKE = os.path.join(os.path.dirname(__file__), "..", "configs", "smoke_probe.yaml")
# one static config (and so one set of compiled functions) for the loop tests: 2 sweep points x 3 seeds
SWEEP = {"train.sweep": "{algo.lr: [0.003, 0.0003]}"}


def _cfg(**sets):
    return C.load_config(SMOKE, [f"{k}={v}" for k, v in sets.items()])


def _keys(*seeds, points=2):
    k = jnp.stack([jax.random.PRNGKey(s) for s in seeds])[None]
    return jnp.broadcast_to(k, (points,) + k.shape[1:])


def _leaves_equal(a, b):
    la, lb = jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)
    return len(la) == len(lb) and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb))


def _run_chunks(tr, runner, hp, n):
    ms = []
    for _ in range(n):
        runner, m = tr.batched("chunk")(runner, hp, tr.env_params)
        ms.append(jax.device_get(m))
    return runner, ms


def test_seeds_determinism_and_no_recompilation():
    cfg = _cfg(**SWEEP)
    tr = make_train(cfg)
    _, hp = tr.grid()
    runner = tr.batched("init")(_keys(0, 1, 0), hp, tr.env_params)
    p0 = jax.device_get(tr.batched("policy")(runner))
    leaf = lambda p, s, i=0: np.concatenate([np.ravel(x[i, s]) for x in jax.tree_util.tree_leaves(p)])
    assert np.array_equal(leaf(p0, 0), leaf(p0, 2))  # same seed, same initial network
    assert not np.allclose(leaf(p0, 0), leaf(p0, 1))  # different seeds, different networks
    runner, ms = _run_chunks(tr, runner, hp, 3)
    p = jax.device_get(tr.batched("policy")(runner))
    assert np.array_equal(leaf(p, 0), leaf(p, 2)) and not np.allclose(leaf(p, 0), leaf(p, 1))
    # sweep: both grid points start from the same network (same seed) and diverge with their lr
    assert np.array_equal(leaf(p0, 0, 0), leaf(p0, 0, 1)) and not np.allclose(leaf(p, 0, 0), leaf(p, 0, 1))
    ret = np.stack([m["episode_return"][0] for m in ms])  # (chunks, seeds)
    np.testing.assert_array_equal(ret[:, 0], ret[:, 2])
    assert not np.array_equal(ret[:, 0], ret[:, 1])
    # the chunk function was traced and compiled once for all chunks: batched functions are
    # jitted per argument signature under chex.assert_max_traces(n=1), so a re-trace would raise
    assert tr.batched("chunk").compiled_count() == 1
    runner, _ = _run_chunks(tr, runner, hp, 1)
    assert tr.batched("chunk").compiled_count() == 1
    # metrics are per chunk and bounded: one scalar per (point, seed)
    assert ms[-1]["goal_rate"].shape == (2, 3) and int(ms[-1]["env_steps"][0, 0]) == 3 * tr.chunk_env_steps


def test_resume_from_checkpoint_is_bit_identical(tmp_path):
    cfg = _cfg(**SWEEP)
    tr = make_train(cfg)
    _, hp = tr.grid()
    keys = _keys(0, 1, 0)
    full, ms_full = _run_chunks(tr, tr.batched("init")(keys, hp, tr.env_params), hp, 4)
    half, _ = _run_chunks(tr, tr.batched("init")(keys, hp, tr.env_params), hp, 2)
    path = str(tmp_path / "ck.msgpack")
    checkpoint.save(path, {"chunk": np.int64(2), "runner": half})
    del half
    shapes = jax.eval_shape(jax.vmap(jax.vmap(tr.init, (0, None, None)), (0, 0, None)), keys, hp, tr.env_params)
    state = checkpoint.load(path, {"chunk": np.int64(0), "runner": zeros_like_shapes(shapes)})
    assert int(state["chunk"]) == 2
    resumed, ms_res = _run_chunks(tr, state["runner"], hp, 2)
    assert _leaves_equal(resumed, full)  # params, optimiser, replay, env states, keys: all bit-identical
    for k in ms_full[-1]:
        np.testing.assert_array_equal(ms_res[-1][k], ms_full[-1][k])


def test_train_scan_equals_chunk_loop_and_sweep_grid():
    """``train`` (scan over chunks) gives the chunk loop's result; a sweep over lr is one call."""
    cfg = _cfg(**SWEEP)
    tr = make_train(cfg)
    points, hp = tr.grid()
    assert points == [{"algo.lr": 0.003}, {"algo.lr": 0.0003}] and hp.lr.shape == (2,)
    keys = _keys(0, 1, 0)
    runner, metrics = tr.batched("train")(keys, hp, tr.env_params)
    assert metrics["goal_rate"].shape == (2, 3, tr.num_chunks)
    loop, _ = _run_chunks(tr, tr.batched("init")(keys, hp, tr.env_params), hp, tr.num_chunks)
    for a, b in zip(jax.tree_util.tree_leaves(tr.batched("policy")(runner)), jax.tree_util.tree_leaves(tr.batched("policy")(loop))):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-6)
    pol = tr.batched("policy")(runner)
    w = jax.tree_util.tree_leaves(pol)[0]
    assert not np.allclose(np.asarray(w[0]), np.asarray(w[1]))  # the two learning rates diverge


def test_success_replay_and_frame_stacks_inside_the_loop():
    """Random play on the memory probe (2-step episodes, GOAL half the time), 3 stacked frames:
    each env's success buffer holds exactly its goal episodes, in order, as found in the main
    replay; the runner's stacks equal the replay's reconstruction."""
    cfg = _cfg(
        **{
            "env.scenario": "probe/memory",
            "env.overrides.num_agents": 1,
            "algo.frame_stack": 3,
            "algo.epsilon.schedule": "constant",
            "algo.epsilon.start": 1.0,
            "algo.buffer_size": 65536,
            "algo.success_replay.enabled": True,
            "algo.success_replay.capacity": 4096,
            "train.num_envs": 4,
            "train.seeds": 1,
        }
    )
    tr = make_train(cfg)
    _, hp = tr.grid()
    runner, _ = _run_chunks(tr, tr.batched("init")(_keys(5, points=1), hp, tr.env_params), hp, 1)
    # replay writes stay in place: the compiled chunk holds no copy of a buffer-sized array (a
    # dynamic-update-slice write fused into the sampling gather made XLA copy the whole buffer
    # every step, i.e. O(capacity) per step, at this capacity)
    shapes = jax.tree_util.tree_map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), (runner, hp, tr.env_params))
    text = tr.batched("chunk").compiled_text(*shapes)
    rows, streams = tr.buffer_rows, tr.streams
    big = [ln for ln in text.splitlines() if " copy(" in ln and f"{rows},{streams}" in ln.split("=")[1][:60]]
    assert big == [], big[:3]
    r = jax.tree_util.tree_map(lambda x: np.asarray(x[0, 0]), runner)
    d = r.buffer.data
    n_rows = int(r.buffer.size)
    assert n_rows == tr.iters_per_chunk  # no wrap-around in this test
    for e in range(tr.E):
        rew, t, term, obs = d.reward[:n_rows, e], d.t[:n_rows, e], d.terminated[:n_rows, e], d.obs[:n_rows, e]
        starts = np.flatnonzero(t == 0)
        goal_rows = []
        for s in starts:
            end = s + 1
            if end < n_rows and term[end] and rew[end] > 0:  # a 2-step episode that ended in a GOAL
                goal_rows += [s, end]
        com = B.success_committed(r.success, e)
        np.testing.assert_array_equal(com.reward[:, 0], rew[goal_rows])
        np.testing.assert_array_equal(com.obs[:, 0], obs[goal_rows])
        np.testing.assert_array_equal(com.t[:, 0], t[goal_rows])
        assert len(goal_rows) > 0
        # frame stack of the current observation == replay reconstruction of the newest transition
        last = (int(r.buffer.ptr) - 1) % B.capacity_rows(r.buffer)
        rb = jax.tree_util.tree_map(lambda x: x, r.buffer)
        batch = B.gather(rb, jnp.array([last]), jnp.array([e]), k=3)
        if term[last]:
            np.testing.assert_array_equal(r.stack[e, 0], np.repeat(r.stack[e, 0, -1:], 3, axis=0))
        else:
            np.testing.assert_array_equal(r.stack[e, 0], np.asarray(batch.next_obs[0]))


def test_dqn_refuses_continuous_env_and_bad_form():
    with pytest.raises(ValueError, match="needs a discrete action space"):
        make_train(_cfg(**{"env.scenario": "probe/continuous", "env.overrides": "{}"}))
    with pytest.raises(ValueError, match="needs 'parameterised'"):
        make_train(_cfg(**{"env.scenario": "probe/parameterised", "env.overrides": "{}", "algo.name": "ddpg", "algo.form": "continuous"}))
