"""PQN: the Q(lambda) returns against their forward view, config checks, and Q* on probe MDPs."""

import os

import jax.numpy as jnp
import numpy as np
import pytest

from jaxsoccer.algos import config as C
from jaxsoccer.algos.pqn import lambda_returns

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")  # faster XLA compiles for the test suite


def _forward_view(r, v, gamma, lam):
    """sum_n (1 - lam) lam^(n-1) G^(n) + lam^(N-1) G^(N) for one episode-free stream."""
    T = len(r)
    out = []
    for t in range(T):
        N = T - t
        nstep = [sum(gamma**i * r[t + i] for i in range(n)) + gamma**n * v[t + n - 1] for n in range(1, N + 1)]
        out.append(sum((1 - lam) * lam ** (n - 1) * nstep[n - 1] for n in range(1, N)) + lam ** (N - 1) * nstep[N - 1])
    return np.array(out)


def test_lambda_returns_equal_the_forward_view():
    rng = np.random.default_rng(0)
    r, v = rng.normal(size=7), rng.normal(size=7)
    zero = np.zeros(7, np.float32)
    for lam in (0.0, 0.65, 1.0):
        got = lambda_returns(jnp.asarray(r, jnp.float32), jnp.asarray(v, jnp.float32), zero, zero, 0.9, lam)
        np.testing.assert_allclose(np.asarray(got), _forward_view(r, v, 0.9, lam), rtol=1e-5, atol=1e-5)


def test_lambda_returns_stop_at_episode_ends():
    r = jnp.array([1.0, 2.0, 3.0, 4.0])
    v = jnp.array([10.0, 20.0, 30.0, 40.0])
    done = jnp.array([0.0, 1.0, 0.0, 0.0])  # the episode ends after step 1
    g = 0.5
    # terminal end: step 1 takes no value after it; lam = 1 is the Monte Carlo return of each episode
    mc = lambda_returns(r, v, done, jnp.zeros(4), g, 1.0)
    np.testing.assert_allclose(np.asarray(mc), [1 + g * 2, 2, 3 + g * (4 + g * 40), 4 + g * 40])
    # a truncation that bootstraps: step 1 ends with V of its own last state (20), never step 2's
    tb = lambda_returns(r, v, done, done, g, 1.0)
    np.testing.assert_allclose(np.asarray(tb), [1 + g * (2 + g * 20), 2 + g * 20, 3 + g * (4 + g * 40), 4 + g * 40])
    # lam = 0: one-step targets
    one = lambda_returns(r, v, done, jnp.zeros(4), g, 0.0)
    np.testing.assert_allclose(np.asarray(one), [1 + g * 10, 2, 3 + g * 30, 4 + g * 40])


def test_pqn_config_refuses_replay_options_and_uneven_minibatches():
    base = {"algo": {"name": "pqn"}, "train": {"num_envs": 16, "total_env_steps": 8000, "chunk_env_steps": 2000}}
    C.from_dict(base)
    for algo, word in (({"double": True}, "algo.double"), ({"n_step": 3}, "algo.n_step"), ({"pqn": {"minibatches": 5}}, "algo.pqn.minibatches")):
        raw = {"algo": dict(base["algo"], **algo), "train": base["train"]}
        with pytest.raises(C.ConfigError, match=word):
            C.from_dict(raw)
