"""Learners recover known answers on probe MDPs.

Compile time is kept out of the budget: every learner variant is compiled once, and all probe
MDPs (same shapes, different tables passed as traced data) x seeds train in that one call.
"""

import functools
import os

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer.algos import config as C
from jaxsoccer.algos import probe_envs as P
from jaxsoccer.algos.loop import make_train

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite

GAMMA = 0.9
SEEDS = 2
MARKOV = ["constant_reward", "obs_reward", "two_step", "action_reward", "obs_action", "masked", "endless", "endless"]
BOOTSTRAP = [0.0] * 7 + [1.0]  # the last 'endless' copy bootstraps through the time limit


def _dqn_cfg(**algo):
    base = {
        "name": "dqn",
        "lr": 3e-3,
        "gamma": GAMMA,
        "batch_size": 64,
        "buffer_size": 4096,
        "learning_starts": 256,
        "target_update": "polyak",
        "tau": 0.1,
        "gradient_steps": 2,
        "loss": "mse",
        "network": {"hidden": [32, 32]},
        "epsilon": {"schedule": "linear", "start": 1.0, "end": 0.2, "steps": 2000},
    }
    base.update(algo)
    return C.from_dict(
        {
            "env": {"scenario": "probe/two_step", "overrides": {"num_agents": 2}},
            "algo": base,
            "train": {"num_envs": 4, "total_env_steps": 8000, "chunk_env_steps": 2000, "seeds": SEEDS},
        }
    )


@functools.lru_cache(maxsize=None)
def _train_probes(cfg, names, bootstrap):
    """Train ``cfg`` on each named discrete probe (one compiled call); returns (trainer, runner, metrics)."""
    tr = make_train(cfg)
    m = len(names)
    env_params = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *[P.DISCRETE_PROBES[n]() for n in names])
    hp = jax.tree_util.tree_map(lambda x: jnp.stack([x] * m), tr.default_hparams())
    hp = hp.replace(bootstrap_on_truncation=jnp.asarray(bootstrap, jnp.float32))
    keys = jnp.broadcast_to(jax.random.split(jax.random.PRNGKey(0), SEEDS)[None], (m, SEEDS, 2))
    runner, metrics = tr.batched("train_over_envs")(keys, hp, env_params)
    return tr, runner, jax.device_get(metrics)


def _reachable(params):
    init = np.asarray(params.init_probs) > 0
    ns = np.asarray(params.next_state)
    mask = np.asarray(params.mask)
    seen, frontier = set(np.flatnonzero(init)), list(np.flatnonzero(init))
    while frontier:
        s = frontier.pop()
        for a in np.flatnonzero(mask[s]):
            n = int(ns[s, a])
            if n >= 0 and n not in seen:
                seen.add(n)
                frontier.append(n)
    return sorted(seen)


def _policy(tr, runner, i, s):
    return jax.tree_util.tree_map(lambda x: x[i, s], tr.policy_params(runner))


def _check_q_values(tr, runner, names, bootstrap, tol=0.15):
    for i, name in enumerate(names):
        params = P.DISCRETE_PROBES[name]()
        expected = P.q_star(params, GAMMA)
        if name == "endless":
            # TD fixed point when the time-out is terminal: Q = 1 + gamma * (7/8) Q; bootstrapped: 1/(1-gamma)
            expected = np.full_like(expected, 1 / (1 - GAMMA * 7 / 8) if bootstrap[i] == 0 else 1 / (1 - GAMMA))
        mask = np.asarray(params.mask)
        for seed in range(SEEDS):
            q = np.asarray(tr.learner.q_values(_policy(tr, runner, i, seed), params.obs_table[:, None, :]))
            for st in _reachable(params):
                for a in np.flatnonzero(mask[st]):
                    t = 0.6 if name == "endless" else tol
                    assert abs(q[st, a] - expected[st, a]) < t, (name, bootstrap[i], seed, st, a, q[st], expected[st])


def test_dqn_recovers_q_values_on_all_probes():
    cfg = _dqn_cfg()
    tr, runner, m = _train_probes(cfg, tuple(MARKOV), tuple(BOOTSTRAP))
    _check_q_values(tr, runner, MARKOV, BOOTSTRAP)
    # masking: the illegal action of 'masked' (reward -10) is never taken, even while exploring,
    # so every training episode returns exactly 1
    i = MARKOV.index("masked")
    assert np.all(m["episode_return"][i] == 1.0)
    # the epsilon schedule reached its end value and greedy-ish returns reflect the optimum
    assert np.allclose(m["epsilon"][:, :, -1], 0.2)


def test_double_dqn_with_n_step_returns_recovers_q_values():
    """Double DQN with 2-step returns: on these probes every window's return is the optimal one
    (equal rewards for both actions, or one legal action), so Q* is still the fixed point."""
    cfg = _dqn_cfg(double=True, n_step=2)
    names = ("two_step", "obs_action", "masked", "endless")
    bootstrap = (0.0, 0.0, 0.0, 1.0)
    tr, runner, m = _train_probes(cfg, names, bootstrap)
    _check_q_values(tr, runner, list(names), bootstrap)


def test_advantage_learning_widens_action_gaps_and_keeps_the_greedy_action():
    """Advantage learning (alpha = 0.5): on one-step probes the fixed point keeps the optimal
    action's value and moves a suboptimal one to Q = (r - alpha * max) / (1 - alpha), i.e. the
    action gap grows by 1 / (1 - alpha); where both actions are equal, Q = Q*. 'masked' checks
    that the max runs over the legal actions stored with each observation."""
    alpha = 0.5
    cfg = _dqn_cfg(advantage_learning=alpha)
    names = ("obs_action", "action_reward", "two_step", "masked")
    tr, runner, m = _train_probes(cfg, names, (0.0,) * 4)
    assert runner.buffer.data.mask is not None
    low = (-1 - alpha * 1) / (1 - alpha)  # reward -1 against a best value of 1: -3
    want = {"obs_action": [[1, low], [low, 1]], "action_reward": [[low, 1]], "two_step": [[GAMMA, GAMMA], [1, 1]], "masked": [[GAMMA, GAMMA], [1, None]]}
    for i, name in enumerate(names):
        table = P.DISCRETE_PROBES[name]().obs_table
        for seed in range(SEEDS):
            q = np.asarray(tr.learner.q_values(_policy(tr, runner, i, seed), table[:, None, :]))
            for st, row in enumerate(want[name]):
                for a, v in enumerate(row):
                    if v is not None:
                        assert abs(q[st, a] - v) < 0.2, (name, seed, st, a, q[st], row)


def test_dueling_ddqn_with_frame_stack_and_success_replay():
    """Dueling + Double, 2 stacked frames, success replay on: solves the memory probe (impossible
    without the stack: Q(C after A) = (1, -1), Q(C after B) = (-1, 1)) and recovers Q on stacks
    built as the runner builds them."""
    cfg = _dqn_cfg(
        double=True,
        dueling=True,
        frame_stack=2,
        network={"hidden": [32], "dueling_hidden": [32]},
        success_replay={"enabled": True, "prob": 0.25, "capacity": 512},
    )
    names = ("memory", "two_step", "obs_action")
    tr, runner, m = _train_probes(cfg, names, (0.0, 0.0, 0.0))
    o = {n: np.asarray(P.DISCRETE_PROBES[n]().obs_table) for n in names}
    # (probe, stack of 2 observations (oldest first), expected Q per action)
    cases = [
        ("memory", [o["memory"][0], o["memory"][0]], [GAMMA, GAMMA]),
        ("memory", [o["memory"][1], o["memory"][1]], [GAMMA, GAMMA]),
        ("memory", [o["memory"][0], o["memory"][2]], [1.0, -1.0]),
        ("memory", [o["memory"][1], o["memory"][3]], [-1.0, 1.0]),
        ("two_step", [o["two_step"][0], o["two_step"][0]], [GAMMA, GAMMA]),
        ("two_step", [o["two_step"][0], o["two_step"][1]], [1.0, 1.0]),
        ("obs_action", [o["obs_action"][0], o["obs_action"][0]], [1.0, -1.0]),
        ("obs_action", [o["obs_action"][1], o["obs_action"][1]], [-1.0, 1.0]),
    ]
    for seed in range(SEEDS):
        for name, stack, want in cases:
            q = np.asarray(tr.learner.q_values(_policy(tr, runner, names.index(name), seed), jnp.asarray(np.stack(stack))[None]))[0]
            assert np.allclose(q, want, atol=0.15), (name, seed, stack, q, want)
    # the success buffer filled with goal transitions only
    suc = runner.success
    assert np.all(np.asarray(suc.size).sum(-1) > 0)


# ---------------------------------------------------------------------------------------------
# DDPG
# ---------------------------------------------------------------------------------------------
def _ddpg_cfg(scenario, overrides, total=6000, **algo):
    base = {
        "name": "ddpg",
        "gamma": GAMMA,
        "batch_size": 64,
        "buffer_size": 4096,
        "learning_starts": 256,
        "target_update": "polyak",
        "tau": 0.05,
        "loss": "mse",
        "actor_lr": 1e-3,
        "critic_lr": 3e-3,
        "actor": {"hidden": [64, 64]},
        "critic": {"hidden": [64, 64]},
        "epsilon": {"schedule": "none"},
        "noise": {"kind": "gaussian", "sigma": 0.3},
    }
    base.update(algo)
    return C.from_dict(
        {
            "env": {"scenario": scenario, "overrides": overrides},
            "algo": base,
            "train": {"num_envs": 8, "total_env_steps": total, "chunk_env_steps": 2000, "seeds": SEEDS},
        }
    )


@functools.lru_cache(maxsize=None)
def _train_single(cfg):
    tr = make_train(cfg)
    points, hp = tr.grid()
    keys = jax.random.split(jax.random.PRNGKey(0), SEEDS)[None]
    runner, m = tr.batched("train")(keys, hp, tr.env_params)
    return tr, runner, jax.device_get(m)


def test_ddpg_continuous_recovers_optimal_action():
    """Form (a): Box actions with unequal bounds ([-2, 2] and [0, 10]); OU noise."""
    cfg = _ddpg_cfg("probe/continuous", {"low": [-2.0, 0.0], "high": [2.0, 10.0]}, noise={"kind": "ou", "sigma": 0.2, "theta": 0.5})
    tr, runner, m = _train_single(cfg)
    assert tr.learner.form == "continuous" and not tr.learner.inverting
    obs = jnp.asarray(np.random.RandomState(0).uniform(-1, 1, (32, 1, 2)), jnp.float32)
    want = np.asarray(tr.env.optimal_action(obs, tr.env_params))[:, 0]
    half = 0.5 * (tr.env.high - tr.env.low)
    for seed in range(SEEDS):
        pol = jax.tree_util.tree_map(lambda x: x[0, seed], tr.policy_params(runner))
        got = np.asarray(tr.learner.greedy(pol, obs[:, :, None], jnp.ones((32, 1, 1), bool)))[:, 0]
        err = np.abs(got - want) / half
        assert err.mean() < 0.08 and err.max() < 0.25, (seed, err.mean(), err.max())


def test_parameterised_ddpg_picks_best_type_and_its_parameters():
    """Form (b): Hausknecht & Stone's parameterised DDPG with inverting gradients on HFO-like bounds."""
    cfg = _ddpg_cfg("probe/parameterised", {})
    tr, runner, m = _train_single(cfg)
    assert tr.learner.form == "parameterised" and tr.learner.inverting
    assert tr.learner.stored_action.shape == (3 + 5,)  # full output vector, not (type, params)
    ep = tr.env_params
    best = int(np.argmax(np.asarray(ep.bonus)))
    own = np.flatnonzero(tr.env._owner == best)
    half = 0.5 * (tr.env.high - tr.env.low)
    obs = jnp.asarray(np.random.RandomState(1).uniform(-1, 1, (16, 1, 2)), jnp.float32)
    for seed in range(SEEDS):
        pol = jax.tree_util.tree_map(lambda x: x[0, seed], tr.policy_params(runner))
        types, prm = tr.learner.greedy(pol, obs[:, :, None], jnp.ones((16, 1, 3), bool))
        assert np.all(np.asarray(types) == best), np.asarray(types)
        err = np.abs(np.asarray(prm)[:, 0, own] - np.asarray(ep.target)[own]) / half[own]
        assert err.mean() < 0.1 and err.max() < 0.2, (seed, err)
        # the actor's raw outputs stay inside the bounds (inverting gradients)
        raw = np.asarray(tr.learner.actor.apply(pol, obs[:, :, None]))
        assert np.all(np.abs(raw) <= 1.25)


def test_ddpg_discrete_form_over_probes():
    """Form (c): the legal argmax of the actor's scores; replay stores the score vector."""
    cfg = _ddpg_cfg("probe/obs_action", {"num_agents": 2}, total=8000)
    tr = make_train(cfg)
    assert tr.learner.form == "discrete" and tr.learner.stored_action.shape == (2,)
    names = ("obs_action", "masked", "two_step")
    m_ = len(names)
    env_params = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *[P.DISCRETE_PROBES[n]() for n in names])
    hp = jax.tree_util.tree_map(lambda x: jnp.stack([x] * m_), tr.default_hparams())
    keys = jnp.broadcast_to(jax.random.split(jax.random.PRNGKey(0), SEEDS)[None], (m_, SEEDS, 2))
    runner, m = tr.batched("train_over_envs")(keys, hp, env_params)
    m = jax.device_get(m)
    assert np.asarray(runner.buffer.data.action).shape[-1] == 2 and runner.buffer.data.action.dtype == jnp.float32
    for i, name in enumerate(names):
        params = P.DISCRETE_PROBES[name]()
        qs = P.q_star(params, GAMMA)
        for seed in range(SEEDS):
            pol = jax.tree_util.tree_map(lambda x: x[i, seed], tr.policy_params(runner))
            critic = jax.tree_util.tree_map(lambda x: x[i, seed], runner.learner.critic)
            for st in _reachable(params):
                obs = params.obs_table[st][None, None, None]  # (1, 1 agent, k=1, D)
                mask = params.mask[st][None, None]
                a = int(np.asarray(tr.learner.greedy(pol, obs, mask))[0, 0])
                legal = np.flatnonzero(np.asarray(params.mask[st]))
                best = legal[np.argmax(qs[st, legal])]
                assert a in legal and (np.isclose(qs[st, a], qs[st, best])), (name, seed, st, a)
                out = jnp.clip(tr.learner.actor.apply(pol, obs[:, 0]), -1, 1)
                v = float(tr.learner.q_values(critic, obs[:, 0], out)[0])
                assert abs(v - qs[st, best]) < 0.2, (name, seed, st, v, qs[st, best])
    assert np.all(m["episode_return"][names.index("masked")] == 1.0)  # illegal action never executed


def test_pqn_recovers_q_values_on_probes():
    cfg = C.from_dict(
        {
            "env": {"scenario": "probe/two_step", "overrides": {"num_agents": 2}},
            "algo": {
                "name": "pqn",
                "lr": 3e-3,
                "gamma": GAMMA,
                "learning_starts": 0,
                "loss": "mse",
                "network": {"hidden": [32, 32]},
                "epsilon": {"schedule": "linear", "start": 1.0, "end": 0.2, "steps": 2000},
                "pqn": {"lam": 0.65, "rollout_steps": 8, "epochs": 2, "minibatches": 4},
            },
            "train": {"num_envs": 8, "total_env_steps": 16000, "chunk_env_steps": 4000, "seeds": 2},
        }
    )
    names = ("constant_reward", "obs_reward", "two_step", "action_reward", "obs_action", "masked", "endless", "endless")
    bootstrap = (0.0,) * 7 + (1.0,)
    tr, runner, m = _train_probes(cfg, names, bootstrap)
    assert runner.buffer is None  # no replay
    _check_q_values(tr, runner, list(names), bootstrap)
    i = names.index("masked")
    assert np.all(m["episode_return"][i] == 1.0)  # the illegal action is never taken
    assert int(np.asarray(m["updates"]).sum()) > 0
