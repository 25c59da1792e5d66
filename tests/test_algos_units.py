"""Unit tests of the learners' pieces: schedules, masking, targets, dueling, buffer, success replay,
frame stacks, inverting gradients, checkpoints and the probe environments' contract."""

import os

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer import registry
from jaxsoccer.algos import buffer as B
from jaxsoccer.algos import common, networks
from jaxsoccer.algos import probe_envs as P
from jaxsoccer.algos.ddpg import detect_form, invert_gradients
from jaxsoccer.algos.dqn import td_targets
from jaxsoccer.game import spaces
from jaxsoccer.util import checkpoint
from jaxsoccer.util.stats import wilson_interval


# ---------------------------------------------------------------------------------------------
# schedules, masking, losses, intervals
# ---------------------------------------------------------------------------------------------
def test_linear_and_step_epsilon_schedules():
    f = lambda kind, t: float(common.epsilon_schedule(kind, 1.0, 0.01, 1000, t))
    assert f("linear", 0) == 1.0
    assert f("linear", 500) == pytest.approx(0.505)
    assert f("linear", 1000) == pytest.approx(0.01)
    assert f("linear", 10**6) == pytest.approx(0.01)
    # seed 004's abrupt schedule: 1.0 for the first `steps` actions, then the end value
    assert f("step", 999) == 1.0 and f("step", 1000) == pytest.approx(0.01)
    assert f("constant", 123) == 1.0 and f("none", 0) == 0.0
    with pytest.raises(ValueError, match="cosine"):
        common.epsilon_schedule("cosine", 1.0, 0.0, 10, 0)


def test_masked_argmax_max_and_random_never_pick_illegal():
    q = jnp.array([[5.0, 1.0, 3.0], [0.0, -1.0, -2.0]])
    mask = jnp.array([[False, True, True], [False, False, False]])
    np.testing.assert_array_equal(common.masked_argmax(q, mask), [2, 0])  # all-illegal row falls back
    np.testing.assert_allclose(common.masked_max(q, mask), [3.0, 0.0])
    m = jnp.array([[True, False, True, False]] * 64)
    draws = jax.vmap(lambda k: common.random_legal(k, m))(jax.random.split(jax.random.PRNGKey(0), 200))
    assert set(np.unique(draws)) == {0, 2}


def test_epsilon_greedy_evaluation_policy():
    """eps 0 is the greedy action; eps 1 a uniformly random legal one; in between a mix."""
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos.dqn import DQN

    algo = C.from_dict({"algo": {"network": {"hidden": [8]}}}).algo
    dqn = DQN(algo, 4, (3,), clip=False)
    params = dqn.net.init(jax.random.PRNGKey(0), jnp.zeros((1, 1, 3)))
    obs = jax.random.normal(jax.random.PRNGKey(1), (2000, 1, 3))
    mask = jnp.broadcast_to(jnp.array([True, True, False, True]), (2000, 4))
    greedy = np.asarray(dqn.greedy(params, obs, mask))
    for eps in (0.0, 0.3, 1.0):
        a = np.asarray(dqn.epsilon_greedy(params, obs, mask, jax.random.PRNGKey(2), eps))
        assert not np.any(a == 2)
        changed = np.mean(a != greedy)
        assert abs(changed - eps * 2 / 3) < 0.05, (eps, changed)  # a random draw matches greedy 1/3 of the time


def test_huber_and_wilson():
    np.testing.assert_allclose(common.huber(jnp.array([0.5, -2.0]), 1.0), [0.125, 1.5])
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_double_vs_vanilla_targets_and_masked_bootstrap():
    # next-state Q: the target net prefers action 0, the online net prefers action 1
    qt = jnp.array([[10.0, 2.0, 50.0]])
    qo = jnp.array([[1.0, 3.0, 100.0]])
    mask = jnp.array([[True, True, False]])  # action 2 is illegal in the next state
    r, f = jnp.array([1.0]), jnp.array([False])
    args = dict(reward=r, terminated=f, truncated=f, next_mask=mask, gamma=0.5, bootstrap_on_truncation=0.0)
    assert float(td_targets(qt, qo, double=False, **args)[0]) == pytest.approx(1 + 0.5 * 10)  # max of target
    assert float(td_targets(qt, qo, double=True, **args)[0]) == pytest.approx(1 + 0.5 * 2)  # target at online argmax
    # terminal: no bootstrap; truncation bootstraps only when asked
    a2 = dict(args, terminated=jnp.array([True]))
    assert float(td_targets(qt, qo, double=False, **a2)[0]) == 1.0
    a3 = dict(args, truncated=jnp.array([True]))
    assert float(td_targets(qt, qo, double=False, **a3)[0]) == 1.0
    a3["bootstrap_on_truncation"] = 1.0
    assert float(td_targets(qt, qo, double=False, **a3)[0]) == pytest.approx(6.0)


def test_default_bootstrap_through_the_frame_limit_only():
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos import hparams as H
    from jaxsoccer.algos.buffer import Batch

    # rows: in play, terminated, frame-limit truncation, untouched-ball truncation
    hp = H.from_config(C.Config())
    batch = Batch(
        obs=None,
        action=None,
        reward=None,
        next_obs=None,
        terminated=jnp.array([False, True, False, False]),
        truncated=jnp.array([False, False, True, True]),
        next_mask=None,
        untouched=jnp.array([False, False, False, True]),
    )
    np.testing.assert_array_equal(np.asarray(common.not_end(batch, hp)), [1.0, 0.0, 1.0, 0.0])
    both = hp.replace(bootstrap_on_untouched=jnp.float32(1.0))
    np.testing.assert_array_equal(np.asarray(common.not_end(batch, both)), [1.0, 0.0, 1.0, 1.0])
    papers = hp.replace(bootstrap_on_truncation=jnp.float32(0.0))  # every trial end terminal
    np.testing.assert_array_equal(np.asarray(common.not_end(batch, papers)), [1.0, 0.0, 0.0, 0.0])


def test_dueling_aggregation_and_network():
    v, a = jnp.array([[2.0]]), jnp.array([[1.0, 2.0, 6.0]])
    q = networks.dueling_aggregate(v, a)
    np.testing.assert_allclose(q, [[0.0, 1.0, 5.0]])
    assert float(q.mean()) == pytest.approx(2.0)  # mean Q = V
    net = networks.QNetwork(num_actions=3, input_ndim=2, hidden=(8,), dueling=True, dueling_hidden=(4,))
    x = jax.random.normal(jax.random.PRNGKey(0), (5, 1, 4))
    params = net.init(jax.random.PRNGKey(1), x)
    assert {"value", "advantage", "value_mlp", "adv_mlp"} <= set(params["params"])
    # adding a constant to every advantage leaves Q unchanged (V + A - mean A)
    p2 = jax.tree_util.tree_map(lambda t: t, params)
    p2["params"]["advantage"]["bias"] = p2["params"]["advantage"]["bias"] + 7.0
    np.testing.assert_allclose(net.apply(params, x), net.apply(p2, x), rtol=1e-5, atol=1e-5)
    # ... while the value bias shifts every Q by the same amount
    p3 = jax.tree_util.tree_map(lambda t: t, params)
    p3["params"]["value"]["bias"] = p3["params"]["value"]["bias"] + 1.5
    np.testing.assert_allclose(net.apply(p3, x) - net.apply(params, x), 1.5, rtol=1e-5)


def test_init_options_and_pluggable_torso():
    x = jnp.ones((1, 1, 256))
    std = {}
    for init in ("lecun", "he", "glorot", "orthogonal"):
        net = networks.QNetwork(num_actions=2, input_ndim=2, hidden=(64,), kinit=init)
        std[init] = float(jnp.std(net.init(jax.random.PRNGKey(0), x)["params"]["mlp"]["dense_0"]["kernel"]))
    assert std["he"] == pytest.approx(std["lecun"] * np.sqrt(2), rel=0.05)
    with pytest.raises(ValueError, match="init 'bogus'"):
        networks.kernel_init("bogus")
    with pytest.raises(ValueError, match="activation"):
        networks.activation("swish2")

    class LastFrame(nn.Module):  # a torso that only looks at the newest frame
        @nn.compact
        def __call__(self, x):
            return x[..., -1, :]

    networks.register_torso("last_frame_test", lambda nd, act, init: LastFrame(), overwrite=True)
    net = networks.QNetwork(num_actions=2, input_ndim=2, hidden=(4,), torso="last_frame_test")
    xs = jax.random.normal(jax.random.PRNGKey(2), (3, 4, 5))
    params = net.init(jax.random.PRNGKey(0), xs)
    xs2 = xs.at[:, :-1].set(0.0)  # older frames do not matter
    np.testing.assert_allclose(net.apply(params, xs), net.apply(params, xs2))
    with pytest.raises(ValueError, match="torso 'nope'"):
        networks.QNetwork(num_actions=2, input_ndim=2, torso="nope").init(jax.random.PRNGKey(0), xs)


# ---------------------------------------------------------------------------------------------
# replay buffer
# ---------------------------------------------------------------------------------------------
def _row(n, value, t=0, term=False, obs_dim=1, next_value=None):
    v = jnp.full((n, obs_dim), value, jnp.float32)
    nv = v + 1 if next_value is None else jnp.full((n, obs_dim), next_value, jnp.float32)
    return B.Transition(
        obs=v,
        action=jnp.arange(n, dtype=jnp.int32),
        reward=jnp.full((n,), value, jnp.float32),
        next_obs=nv,
        terminated=jnp.full((n,), term),
        truncated=jnp.zeros((n,), bool),
        next_mask=jnp.ones((n, 2), bool),
        t=jnp.full((n,), t, jnp.int32),
        untouched=jnp.zeros((n,), bool),
    )


def test_buffer_wraparound_keeps_newest_rows():
    buf = B.init(_row(3, 0.0), rows=5)
    add = jax.jit(B.add)
    for i in range(7):
        buf = add(buf, _row(3, float(i)))
    assert int(buf.ptr) == 2 and int(buf.size) == 5
    np.testing.assert_array_equal(np.asarray(buf.data.reward[:, 0]), [5, 6, 2, 3, 4])
    # every sample comes from the stored rows 2..6, all columns
    rows, cols, age = B.sample_indices(buf, jax.random.PRNGKey(0), 4096)
    vals = np.asarray(buf.data.reward[rows, cols])
    assert set(np.unique(vals)) == {2, 3, 4, 5, 6}
    assert set(np.unique(np.asarray(cols))) == {0, 1, 2}
    np.testing.assert_array_equal(np.asarray(buf.data.reward[(buf.ptr - buf.size + age) % 5, 0]), vals)
    assert B.num_rows(10, 3) == 4


def _jaxpr_profile(rows):
    buf = B.init(_row(4, 0.0, obs_dim=6), rows=rows)
    jaxpr = jax.make_jaxpr(lambda b, k: B.sample(b, k, 32, 3))(buf, jax.random.PRNGKey(0))
    outs = [v.aval for e in jaxpr.jaxpr.eqns for v in e.outvars]
    prims = [e.primitive.name for e in jaxpr.jaxpr.eqns]
    return prims, max(int(np.prod(a.shape)) for a in outs)


def test_sampling_cost_does_not_grow_with_capacity():
    """O(batch) sampling: the sampling program is the same for a 100-row and a 100,000-row buffer,
    and no intermediate is larger than the batch (32 x 3 frames x 6 features)."""
    small, big = _jaxpr_profile(100), _jaxpr_profile(100_000)
    assert small[0] == big[0]
    assert big[1] == small[1] <= 32 * 3 * 6


def test_frame_stacks_at_episode_boundaries():
    """k = 3, one stream. Episode 1: obs 10, 11, 12, final_obs 13 (terminal); episode 2: 20, 21, ...
    The final transition's next stack pushes final_obs; a new stack starts from the reset obs."""
    buf = B.init(_row(1, 0.0), rows=16)
    seq = [(10, 0, False, 11), (11, 1, False, 12), (12, 2, True, 13), (20, 0, False, 21), (21, 1, False, 22)]
    for v, t, term, nv in seq:
        buf = B.add(buf, _row(1, float(v), t=t, term=term, next_value=float(nv)))
    rows = jnp.arange(5)
    batch = B.gather(buf, rows, jnp.zeros(5, jnp.int32), k=3)
    obs = np.asarray(batch.obs[..., 0])
    nxt = np.asarray(batch.next_obs[..., 0])
    np.testing.assert_array_equal(obs, [[10, 10, 10], [10, 10, 11], [10, 11, 12], [20, 20, 20], [20, 20, 21]])
    np.testing.assert_array_equal(nxt, [[10, 10, 11], [10, 11, 12], [11, 12, 13], [20, 20, 21], [20, 21, 22]])
    # the runner's stacks (stack_reset / stack_push) agree with the reconstruction
    st = common.stack_reset(jnp.full((1, 1, 1), 10.0), 3)
    st = common.stack_push(st, jnp.full((1, 1, 1), 11.0))
    np.testing.assert_array_equal(np.asarray(st[0, 0, :, 0]), obs[1])
    # a full buffer never samples the oldest k-1 rows (their stacks would reach overwritten frames)
    full = B.init(_row(1, 0.0), rows=4)
    for i in range(9):
        full = B.add(full, _row(1, float(i), t=i))
    _, _, age = B.sample_indices(full, jax.random.PRNGKey(1), 512, k=3)
    assert int(age.min()) == 2


def _trunc_row(n, value, t=0, term=False, trunc=False, next_value=None):
    return _row(n, value, t=t, term=term, next_value=next_value).replace(truncated=jnp.full((n,), trunc))


def test_n_step_returns_stop_at_episode_ends_and_at_the_newest_row():
    """k = 2, n = 3, gamma = 0.5, one stream. Episode 1: obs/reward 10, 11, 12 (terminal, final obs
    13); episode 2: 20 (truncated, final obs 21); episode 3: 30, 31 (still running: 31 is newest)."""
    buf = B.init(_row(1, 0.0), rows=16)
    seq = [
        (10, 0, False, False, 11),
        (11, 1, False, False, 12),
        (12, 2, True, False, 13),
        (20, 0, False, True, 21),
        (30, 0, False, False, 31),
        (31, 1, False, False, 32),
    ]
    for v, t, term, trunc, nv in seq:
        buf = B.add(buf, _trunc_row(1, float(v), t=t, term=term, trunc=trunc, next_value=float(nv)))
    rows, cols = jnp.arange(6), jnp.zeros(6, jnp.int32)
    one = B.gather(buf, rows, cols, k=2)
    b = B.gather(buf, rows, cols, k=2, n_step=3, gamma=0.5)
    assert one.discount is None
    np.testing.assert_allclose(np.asarray(b.reward), [10 + 5.5 + 3, 11 + 6, 12, 20, 30 + 15.5, 31])
    np.testing.assert_allclose(np.asarray(b.discount), [0.125, 0.25, 0.5, 0.5, 0.25, 0.5])
    np.testing.assert_array_equal(np.asarray(b.terminated), [True, True, True, False, False, False])
    np.testing.assert_array_equal(np.asarray(b.truncated), [False, False, False, True, False, False])
    # the observation stack is the sampled row's; the next stack is the last row read's
    np.testing.assert_array_equal(np.asarray(b.obs), np.asarray(one.obs))
    np.testing.assert_array_equal(np.asarray(b.next_obs[..., 0]), [[12, 13], [12, 13], [12, 13], [20, 21], [31, 32], [31, 32]])
    np.testing.assert_array_equal(np.asarray(b.action), np.asarray(one.action))
    # the learners bootstrap with gamma^m from the batch, gamma itself for one-step batches
    hp = type("HP", (), {"gamma": 0.9})()
    assert common.bootstrap_discount(hp, one) == 0.9
    assert common.bootstrap_discount(hp, b) is b.discount
    # a full, wrapped buffer: the window reads forward across the physical end of the ring
    ring = B.init(_row(1, 0.0), rows=4)
    for i in range(6):
        ring = B.add(ring, _row(1, float(i), t=i))
    w = B.gather(ring, jnp.array([3, 0]), jnp.zeros(2, jnp.int32), k=1, n_step=3, gamma=1.0)
    np.testing.assert_allclose(np.asarray(w.reward), [3 + 4 + 5, 4 + 5])  # row 3 holds 3, rows 0, 1 hold 4, 5


def test_success_replay_n_step_windows_stay_inside_committed_episodes():
    _E, C = 1, 8
    sb = B.success_init(jax.tree_util.tree_map(lambda x: x[:, None], _row(1, 0.0)), C)
    # (100, 101, 102: GOAL), (200, 201: no goal, dropped), (300, 301: GOAL)
    for base, n, goal in [(100, 3, True), (200, 2, False), (300, 2, True)]:
        for t in range(n):
            end = t == n - 1
            step = jax.tree_util.tree_map(lambda x: x[:, None], _row(1, float(base + t), t=t, term=end and goal, next_value=float(base + t + 1)))
            step = step.replace(truncated=jnp.full((1, 1), end and not goal))
            sb = B.success_add(sb, step, jnp.array([end]), jnp.array([end and goal]))
    b = B.success_sample(sb, jax.random.PRNGKey(0), 512, k=1, n_step=3, gamma=1.0)
    got = dict(zip(np.asarray(b.obs[:, -1, 0]).astype(int), np.asarray(b.reward)))
    assert got == {100: 303, 101: 203, 102: 102, 300: 601, 301: 301}
    assert bool(np.all(np.asarray(b.terminated)))


def test_success_replay_holds_exactly_the_goal_episodes_in_order():
    E, C = 2, 6
    ex = jax.tree_util.tree_map(lambda x: x.reshape((E, 1) + x.shape[1:]), _row(E, 0.0))
    sb = B.success_init(ex, C)
    add = jax.jit(B.success_add)
    # env 0: ep1 (3 steps, GOAL), ep2 (2 steps, no goal), ep3 (2 steps, GOAL), ep4 (4 steps, GOAL)
    # env 1: one 3-step episode without a goal, then idles in a long episode
    episodes0 = [(100, 3, True), (200, 2, False), (300, 2, True), (400, 4, True)]
    steps0 = [(base + t, t == n - 1, goal and t == n - 1) for base, n, goal in episodes0 for t in range(n)]
    snapshots = {}
    for i, (v0, done0, goal0) in enumerate(steps0):
        v1, done1 = 900 + i, i == 2
        step = _row(2, 0.0)
        step = step.replace(obs=jnp.array([[v0], [v1]], jnp.float32), reward=jnp.array([v0, v1], jnp.float32))
        step = jax.tree_util.tree_map(lambda x: x.reshape((E, 1) + x.shape[1:]), step)
        sb = add(sb, step, jnp.array([done0, done1]), jnp.array([goal0, False]))
        snapshots[i] = sb
    got = lambda s: list(np.asarray(B.success_committed(s, 0).reward[:, 0]).astype(int))
    assert got(snapshots[2]) == [100, 101, 102]  # after the first goal: exactly that episode, in order
    assert got(snapshots[4]) == [100, 101, 102]  # the failed episode was dropped
    assert got(snapshots[6]) == [100, 101, 102, 300, 301]
    # ring of 6: the 4-step goal episode overwrites the oldest, leaving the newest 6 goal transitions
    assert got(sb) == [300, 301, 400, 401, 402, 403]
    assert int(sb.size[1]) == 0  # env 1 never scored
    # mid-episode, tentative rows never count: while ep4 runs, the committed part only shrinks
    assert got(snapshots[8]) == [101, 102, 300, 301]  # 2 tentative rows overwrote 100 (and a free slot)
    # sampling draws only committed rows, and both frames of a stack come from the same episode
    batch = B.success_sample(sb, jax.random.PRNGKey(0), 2048, k=2)
    assert set(np.unique(np.asarray(batch.reward)).astype(int)) == {300, 301, 400, 401, 402, 403}
    m = B.mix(jax.random.PRNGKey(1), B.sample(B.add(B.init(_row(1, 0.0), 4), _row(1, -1.0)), jax.random.PRNGKey(2), 2048, 2), batch, 1.0, jnp.bool_(True))
    assert np.all(np.asarray(m.reward) >= 300)
    m0 = B.mix(jax.random.PRNGKey(1), batch.replace(reward=batch.reward * 0 - 1), batch, 1.0, jnp.bool_(False))
    assert np.all(np.asarray(m0.reward) == -1)


# ---------------------------------------------------------------------------------------------
# DDPG pieces
# ---------------------------------------------------------------------------------------------
def test_inverting_gradients():
    g = invert_gradients(jnp.array([1.0, -1.0, 1.0, -1.0]), jnp.array([0.5, 0.5, 1.2, -1.4]))
    np.testing.assert_allclose(g, [0.25, -0.75, -0.1, 0.2], rtol=1e-6)  # shrinks near, reverses past a bound


def test_ddpg_form_detection():
    d = spaces.Discrete(4, shape=(1,))
    b = spaces.Box(-1, 1, (1, 2))
    assert detect_form(d, "auto") == "discrete"
    assert detect_form(b, "auto") == "continuous"
    assert detect_form(spaces.Tuple([d, b]), "auto") == "parameterised"
    with pytest.raises(ValueError, match="needs 'continuous'"):
        detect_form(b, "discrete")


# ---------------------------------------------------------------------------------------------
# checkpoints
# ---------------------------------------------------------------------------------------------
def test_checkpoint_roundtrip_atomic_and_mismatch(tmp_path):
    tree = {"a": jnp.arange(3.0), "k": jax.random.key(3), "raw": jax.random.PRNGKey(1), "n": np.int64(5)}
    path = str(tmp_path / "c.msgpack")
    checkpoint.save(path, tree)
    assert sorted(os.listdir(tmp_path)) == ["c.msgpack"]  # no temp file left behind
    back = checkpoint.load(path, tree)
    np.testing.assert_array_equal(back["a"], tree["a"])
    np.testing.assert_array_equal(jax.random.key_data(back["k"]), jax.random.key_data(tree["k"]))
    assert int(back["n"]) == 5
    with pytest.raises(ValueError, match="does not match"):
        checkpoint.load(path, {"other": jnp.zeros(2)})
    with pytest.raises(ValueError, match="cannot read"):
        checkpoint.load(str(tmp_path / "missing"), tree)


# ---------------------------------------------------------------------------------------------
# probe environments follow the env contract
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["probe/two_step", "probe/continuous", "probe/parameterised"])
def test_probe_env_contract(name):
    env, params = registry.make(name, num_agents=2)
    key = jax.random.PRNGKey(0)
    obs, st = env.reset(key, params)
    assert obs.shape == (2,) + env.observation_space(params).shape[1:] and obs.dtype == jnp.float32
    act = env.action_space(params).sample(key)
    obs2, st2, r, term, trunc, info = jax.jit(env.step)(key, st, act, params)
    assert r.shape == (2,) and term.shape == () and trunc.shape == ()
    assert {"final_obs", "status", "episode_stats", "reward_terms"} <= set(info)
    assert {"length", "goals", "passes", "assists"} <= set(info["episode_stats"])
    assert info["final_obs"].shape == obs.shape
    if name == "probe/two_step":
        assert not bool(term) and np.all(info["action_mask"]) and int(info["status"]) == 0
        np.testing.assert_array_equal(info["final_obs"], obs2)  # not done: final_obs == obs
        obs3, _, r3, term3, _, info3 = env.step(key, st2, act, params)
        assert bool(term3) and int(info3["status"]) == 1 and np.all(r3 == 1.0)  # GOAL, autoreset
        np.testing.assert_array_equal(obs3, params.obs_table[jnp.array([0, 0])])


def test_q_star_and_all_discrete_probes_share_shapes():
    shapes = {jax.tree_util.tree_map(lambda x: x.shape, f()).__repr__() for f in P.DISCRETE_PROBES.values()}
    assert len(shapes) == 1  # one compiled loop trains any of them
    np.testing.assert_allclose(P.q_star(P.two_step(), 0.9)[:2], [[0.9, 0.9], [1.0, 1.0]])
    np.testing.assert_allclose(P.q_star(P.masked(), 0.9)[0], [0.9, 0.9])  # the illegal -10 is not bootstrapped


def test_compiled_functions_refuse_silent_retraces():
    """Batched loop functions are jitted per argument signature under chex.assert_max_traces(n=1):
    a new signature compiles once; re-tracing a signature already compiled raises."""
    from jaxsoccer.algos.compiled import Compiled

    f = Compiled(lambda x: x * 2.0, label="double")
    np.testing.assert_allclose(f(jnp.ones(3)), 2.0)
    f(jnp.ones(3))
    f(jnp.ones(4))  # a new shape is a new signature: compiled once more, legitimately
    assert f.compiled_count() == 2
    for jf in f._by_sig.values():  # force jit to trace again for a signature it has seen
        jf.clear_cache()
    with pytest.raises(AssertionError, match="traced > 1 times"):
        f(jnp.ones(3))


def test_learning_rate_decays_linearly_to_lr_end_over_the_run():
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos.loop import Trainer

    base = C.load_config("configs/smoke.yaml")
    const = Trainer(base)
    cfg = C.load_config("configs/smoke.yaml", sets=["algo.lr=1e-3", "algo.lr_end=1e-4"])
    tr = Trainer(cfg)
    n = tr.learner.lr_decay_updates
    a = cfg.algo
    assert n == max(1, (tr.total_env_steps - a.learning_starts) // tr.steps_per_iter * a.gradient_steps)

    class HP:  # the only field the schedule reads
        lr = jnp.float32(1e-3)

    lr = lambda u: float(tr.learner.learning_rate(HP, jnp.int32(u)))
    np.testing.assert_allclose([lr(0), lr(n // 2), lr(n), lr(10 * n)], [1e-3, 5.5e-4, 1e-4, 1e-4], rtol=1e-3)
    assert float(const.learner.learning_rate(HP, jnp.int32(n))) == pytest.approx(1e-3)  # null: constant
    with pytest.raises(C.ConfigError, match="lr_end"):
        C.load_config("configs/smoke.yaml", sets=["algo.lr_end=-1"])


def test_policy_average_is_a_moving_average_of_the_online_parameters():
    """algo.policy_average: each update moves the saved policy's parameters towards the new
    online ones by the rate; 0 = the online parameters."""
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos import hparams as H
    from jaxsoccer.algos.buffer import Batch
    from jaxsoccer.algos.dqn import DQN

    rate = 0.25
    cfg = C.from_dict({"algo": {"network": {"hidden": [8]}, "policy_average": rate, "lr": 1e-2}})
    hp = H.from_config(cfg)
    dqn = DQN(cfg.algo, 3, (2,), clip=False)
    ls = dqn.init(jax.random.PRNGKey(0), hp)
    assert dqn.policy_params(ls) is ls.avg_params
    k = jax.random.split(jax.random.PRNGKey(1), 3)
    batch = Batch(
        obs=jax.random.normal(k[0], (16, 1, 2)),
        action=jnp.arange(16) % 3,
        reward=jax.random.normal(k[1], (16,)),
        next_obs=jax.random.normal(k[2], (16, 1, 2)),
        terminated=jnp.zeros(16, bool),
        truncated=jnp.zeros(16, bool),
        next_mask=jnp.ones((16, 3), bool),
        untouched=jnp.zeros(16, bool),
    )
    expect = ls.params
    for _ in range(3):
        new, _ = dqn.update(ls, hp, batch)
        expect = jax.tree_util.tree_map(lambda a, p: (1 - rate) * a + rate * p, expect, new.params)
        ls = new
    jax.tree_util.tree_map(lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-7), dqn.policy_params(ls), expect)
    diff = jax.tree_util.tree_map(lambda a, b: float(jnp.max(jnp.abs(a - b))), ls.params, ls.avg_params)
    assert max(jax.tree_util.tree_leaves(diff)) > 1e-4  # the average lags the online parameters
    plain = DQN(C.from_dict({"algo": {"network": {"hidden": [8]}}}).algo, 3, (2,), clip=False)
    pls = plain.init(jax.random.PRNGKey(0), hp)
    assert pls.avg_params is None and plain.policy_params(pls) is pls.params
    # the training loop saves and evaluates the average
    from jaxsoccer.algos.loop import Trainer

    tr = Trainer(C.load_config("configs/smoke.yaml", sets=["algo.policy_average=0.01"]))
    runner = tr.init(jax.random.PRNGKey(0), tr.default_hparams())
    assert tr.policy_params(runner) is runner.learner.avg_params


def test_act_with_average_acts_with_the_averaged_parameters():
    """algo.act_with_average: exploration acts greedily w.r.t. the averaged parameters, not the
    online ones (epsilon 0 here, so the action is the greedy one)."""
    from jaxsoccer.algos import config as C
    from jaxsoccer.algos import hparams as H
    from jaxsoccer.algos.dqn import DQN

    algo = {"network": {"hidden": [8]}, "policy_average": 0.1, "epsilon": {"start": 0.0, "end": 0.0}}
    obs = jax.random.normal(jax.random.PRNGKey(2), (64, 1, 1, 2)) * 3.0  # (E, A, k, obs)
    mask = jnp.ones((64, 1, 3), bool)
    acts = {}
    for flag in (False, True):
        cfg = C.from_dict({"algo": dict(algo, act_with_average=flag)})
        hp = H.from_config(cfg)
        dqn = DQN(cfg.algo, 3, (2,), clip=False)
        ls = dqn.init(jax.random.PRNGKey(0), hp)
        ls = ls.replace(avg_params=dqn.init(jax.random.PRNGKey(5), hp).params)  # an average unlike the online
        a, stored, _, eps = dqn.act(ls, hp, obs, mask, jax.random.PRNGKey(3), jnp.int32(10), None)
        assert float(eps) == 0.0
        used = ls.avg_params if flag else ls.params
        np.testing.assert_array_equal(np.asarray(a), np.asarray(dqn.greedy(used, obs, mask)))
        acts[flag] = np.asarray(a)
    assert (acts[True] != acts[False]).any()  # the two parameter sets disagree somewhere
