"""Batched rollouts with per-episode statistics, for research code.

    import jaxsoccer
    env, params = jaxsoccer.make("2v2")
    eps = jaxsoccer.rollout(env, params, None, jax.random.PRNGKey(0), num_envs=512, num_steps=1000)
    jaxsoccer.episodes.summary(eps)     # {'episodes': ..., 'goal_rate': ..., 'goal_rate_ci95': ...}

``policy`` is ``policy(key, obs, state) -> action`` for one game (``obs`` (A, dim), ``state`` the
game's EnvState; ``env.action_mask(state, params)`` gives the legal actions); it is vmapped over the
envs and jitted with the game. ``None``: uniformly random **legal** actions (the masked sample of
discrete action sets; ``env.action_space().sample(key)`` alone also draws illegal ones). A policy
with a carry (a frame stack, an RNN state) is an object with ``init_carry(obs) -> carry`` (a
trial's first observation), ``step(key, obs, state, carry) -> action`` and ``push(carry, obs) ->
carry`` (after each step), as :func:`jaxsoccer.load_policy` returns.

Every env plays ``num_steps`` steps from its own ``env.reset`` with autoreset; the envs are split
over the local devices (one CPU device per core, see :mod:`jaxsoccer.util.parallel`) when their
number divides evenly. The result holds the episodes that ended within the budget (an episode
still running at the end is counted in ``unfinished`` and not reported), ordered by env then by
end step.
"""

from __future__ import annotations

import math
from typing import Callable, Dict

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer.game import spaces as js
from jaxsoccer.game.state import GOAL, STATUS_STRINGS
from jaxsoccer.util import parallel
from jaxsoccer.util.stats import wilson_interval

STAT_KEYS = ("status", "length", "return", "goals", "passes", "assists", "env", "end_step")


def masked_random(env, params) -> Callable:
    """``policy(key, obs, state)``: uniform over the legal actions where the action set is
    discrete and masked, else a uniform sample of the action space."""
    space = env.action_space(params)
    if isinstance(space, js.Discrete):
        return lambda key, obs, state: space.sample(key, mask=env.action_mask(state, params))
    return lambda key, obs, state: space.sample(key)


def _carry_policy(policy):
    """``(init_carry, step, push)`` of either policy protocol."""
    if all(hasattr(policy, m) for m in ("init_carry", "step", "push")):
        return policy.init_carry, policy.step, policy.push
    if not callable(policy):
        raise ValueError(f"policy {policy!r}: give policy(key, obs, state) -> action, an object with init_carry / step / push, or None")
    return (lambda obs: jnp.zeros(())), (lambda key, obs, state, carry: policy(key, obs, state)), (lambda carry, obs: carry)


def rollout_fn(env, params, policy=None, *, num_envs: int, num_steps: int):
    """The jitted (and, where it divides, device-split) batch behind :func:`rollout`:
    ``fn(keys (num_envs, 2)) -> {name: (num_envs, num_steps, ...)}`` with an ``ended`` flag per
    step and the finished episode's statistics where it is set."""
    for name, v in (("num_envs", num_envs), ("num_steps", num_steps)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} = {v!r} must be an integer >= 1")
    init_carry, step_policy, push = _carry_policy(masked_random(env, params) if policy is None else policy)
    A = env.num_agents

    def one_env(key):
        k0, key = jax.random.split(key)
        obs, state = env.reset(k0, params)

        def body(c, k):
            obs, state, carry, ret = c
            ka, ks = jax.random.split(k)
            action = step_policy(ka, obs, state, carry)
            obs2, state2, r, term, trunc, info = env.step(ks, state, action, params)
            done = term | trunc
            ret = ret + r.astype(jnp.float32)
            es = info["episode_stats"]
            out = dict(ended=done, status=info["status"], length=es["length"], goals=es["goals"], passes=es["passes"], assists=es["assists"])
            out["return"] = ret
            carry2 = jax.tree.map(lambda fresh, kept: jnp.where(done, fresh, kept), init_carry(obs2), push(carry, obs2))
            return (obs2, state2, carry2, jnp.where(done, 0.0, ret)), out

        first = (obs, state, init_carry(obs), jnp.zeros((A,), jnp.float32))
        _, out = jax.lax.scan(body, first, jax.random.split(key, num_steps))
        return out

    return parallel.shard_batched(jax.vmap(one_env))


def rollout(env, params, policy=None, key=None, num_envs: int = 64, num_steps: int = 1000) -> Dict[str, np.ndarray]:
    """Play ``num_envs`` games for ``num_steps`` steps each (see the module docstring); returns
    host arrays over the ``N`` finished episodes: ``status`` (N,) (HFO's codes, GOAL = 1),
    ``length`` (N,) cycles, ``return`` (N, A) summed env reward, ``goals`` / ``passes`` /
    ``assists`` (N, A) of each controlled player, ``env`` and ``end_step`` (N,) where it ended,
    and ``unfinished`` (): the envs whose last episode was still running."""
    key = jax.random.PRNGKey(0) if key is None else key
    out = jax.device_get(rollout_fn(env, params, policy, num_envs=num_envs, num_steps=num_steps)(jax.random.split(key, num_envs)))
    ended = np.asarray(out["ended"], bool)  # (E, T)
    e_idx, t_idx = np.nonzero(ended)
    res = {k: np.asarray(out[k])[e_idx, t_idx] for k in ("status", "length", "return", "goals", "passes", "assists")}
    res["env"], res["end_step"] = e_idx.astype(np.int32), t_idx.astype(np.int32)
    res["unfinished"] = np.asarray(int(np.sum(~ended[:, -1])), np.int32)
    return res


def summary(episodes: Dict[str, np.ndarray]) -> Dict[str, float]:
    """Counts and rates of a :func:`rollout` result: episodes, each HFO outcome's share, the goal
    rate with its 95 % Wilson interval, mean length and mean return per agent."""
    st = np.asarray(episodes["status"])
    n = int(st.size)
    out = {"episodes": n, "unfinished": int(episodes.get("unfinished", 0))}
    for code in range(1, 5):
        out[STATUS_STRINGS[code]] = float(np.mean(st == code)) if n else math.nan
    k = int(np.sum(st == GOAL))
    out["goal_rate"] = k / n if n else math.nan
    out["goal_rate_ci95"] = wilson_interval(k, n) if n else (math.nan, math.nan)
    out["mean_length"] = float(np.mean(episodes["length"])) if n else math.nan
    out["mean_return"] = np.mean(episodes["return"], axis=0).tolist() if n else []
    return out
