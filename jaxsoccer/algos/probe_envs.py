"""Tiny probe environments with known answers, for testing the learners in seconds.

They follow the soccer env's contract exactly (array-first over ``A`` agents, same-step autoreset,
``info`` with ``final_obs``, ``status``, masks, ``episode_stats`` and ``reward_terms``), so the
learners never special-case them.

* :class:`DiscreteProbeEnv`: a tabular MDP whose tables live in :class:`DiscreteProbeParams`
  (traced data). All named discrete probes share one shape (4 states, 2 actions, 3-dim obs), so a
  test can stack several MDPs and train on all of them in one compiled call. Each agent runs its
  own copy of the MDP; the episode ends for all agents when any agent reaches a terminal state
  (the probes' episode lengths do not depend on the actions, so this never cuts an agent short).
* :class:`ContinuousProbeEnv`: one-step episodes, reward ``-mean(((a - a*(obs)) / half_range)^2)``
  with the known optimal action ``a*(obs) = clip(W obs + b)``.
* :class:`ParamProbeEnv`: one-step parameterised-action episodes: reward ``bonus[type]`` minus a
  squared error of that type's parameters to a known target.

Status: a terminal transition with positive reward is a GOAL (1), any other terminal is
CAPTURED_BY_DEFENSE (2), a time-out is OUT_OF_TIME (4).
"""

from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer.game import spaces
from jaxsoccer.registry import register

IN_GAME, GOAL, CAPTURED, OUT_OF_BOUNDS, OUT_OF_TIME = 0, 1, 2, 3, 4

NUM_STATES, NUM_ACTIONS, OBS_DIM = 4, 2, 3


def _stats(length, goals, num_agents):
    z = jnp.zeros((num_agents,), jnp.int32)
    return {"length": length, "goals": goals, "passes": z, "assists": z}


# ---------------------------------------------------------------------------------------------
# Discrete tabular probe
# ---------------------------------------------------------------------------------------------
@struct.dataclass
class DiscreteProbeParams:
    obs_table: jax.Array  # (S, D) float32: observation of each state
    reward: jax.Array  # (S, N) float32
    next_state: jax.Array  # (S, N) int32, -1 = terminal
    mask: jax.Array  # (S, N) bool legal actions
    init_probs: jax.Array  # (S,) float32 start distribution
    max_steps: jax.Array  # () int32 time limit (truncation)


@struct.dataclass
class DiscreteProbeState:
    s: jax.Array  # (A,) int32
    t: jax.Array  # () int32 steps taken in this episode
    goals: jax.Array  # (A,) int32 goals in this episode


class DiscreteProbeEnv:
    """Tabular MDP probe; ``A`` independent copies of the MDP, one per controlled agent."""

    def __init__(self, num_agents: int = 1, num_states: int = NUM_STATES, num_actions: int = NUM_ACTIONS, obs_dim: int = OBS_DIM):
        if num_agents < 1:
            raise ValueError(f"num_agents must be >= 1, got {num_agents}")
        self.num_agents, self.num_states, self.num_actions, self.obs_dim = num_agents, num_states, num_actions, obs_dim

    def action_space(self, params=None):
        return spaces.Discrete(self.num_actions, shape=(self.num_agents,))

    def observation_space(self, params=None):
        return spaces.Box(-1.0, 1.0, (self.num_agents, self.obs_dim))

    def _draw(self, key, params):
        logits = jnp.log(params.init_probs)
        return jax.random.categorical(key, logits, shape=(self.num_agents,)).astype(jnp.int32)

    def reset(self, key, params):
        s = self._draw(key, params)
        z = jnp.zeros((self.num_agents,), jnp.int32)
        return params.obs_table[s], DiscreteProbeState(s=s, t=jnp.int32(0), goals=z)

    def action_mask(self, state, params=None):
        if params is None:
            return jnp.ones((self.num_agents, self.num_actions), bool)
        return params.mask[state.s]

    def step(self, key, state, action, params):
        action = jnp.asarray(action, jnp.int32)
        s = state.s
        r = params.reward[s, action].astype(jnp.float32)
        ns = params.next_state[s, action]
        end = ns < 0
        terminated = jnp.any(end)
        t = state.t + 1
        truncated = (t >= params.max_steps) & ~terminated
        done = terminated | truncated
        goal_flags = end & (r > 0)
        goals = state.goals + goal_flags.astype(jnp.int32)
        nsc = jnp.where(end, 0, ns)
        final_obs = jnp.where(end[:, None], 0.0, params.obs_table[nsc]).astype(jnp.float32)
        final_mask = jnp.where(end[:, None], True, params.mask[nsc])
        status = jnp.where(terminated, jnp.where(jnp.any(goal_flags), GOAL, CAPTURED), jnp.where(truncated, OUT_OF_TIME, IN_GAME)).astype(jnp.int32)
        rs = self._draw(key, params)
        s_new = jnp.where(done, rs, nsc)
        obs = params.obs_table[s_new].astype(jnp.float32)
        new_state = DiscreteProbeState(s=s_new, t=jnp.where(done, 0, t).astype(jnp.int32), goals=jnp.where(done, 0, goals))
        info = {
            "final_obs": final_obs,
            "status": status,
            "action_mask": params.mask[s_new],
            "final_action_mask": final_mask,
            "episode_stats": _stats(t.astype(jnp.int32), goals, self.num_agents),
            "reward_terms": {"probe": r},
        }
        return obs, new_state, r, terminated, truncated, info


def _table(init, reward, next_state, obs=None, mask=None, max_steps=8):
    """Build :class:`DiscreteProbeParams` from small nested lists (4 states x 2 actions)."""
    if obs is None:
        obs = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]
    if mask is None:
        mask = np.ones((NUM_STATES, NUM_ACTIONS), bool)
    p = np.asarray(init, np.float32)
    return DiscreteProbeParams(
        obs_table=jnp.asarray(obs, jnp.float32),
        reward=jnp.asarray(reward, jnp.float32),
        next_state=jnp.asarray(next_state, jnp.int32),
        mask=jnp.asarray(mask, bool),
        init_probs=jnp.asarray(p / p.sum()),
        max_steps=jnp.int32(max_steps),
    )


_END = [-1, -1]


def constant_reward():
    """One state, reward 1 whatever the action, then terminal: Q = 1."""
    return _table([1, 0, 0, 0], [[1, 1], [0, 0], [0, 0], [0, 0]], [_END] * 4)


def obs_reward():
    """Two start states (seen in the obs), reward +1 / -1 by state, terminal: Q(s0) = 1, Q(s1) = -1."""
    return _table([1, 1, 0, 0], [[1, 1], [-1, -1], [0, 0], [0, 0]], [_END] * 4)


def two_step():
    """s0 -> s1 with reward 0, then reward 1 and terminal: Q(s0) = gamma, Q(s1) = 1."""
    return _table([1, 0, 0, 0], [[0, 0], [1, 1], [0, 0], [0, 0]], [[1, 1], _END, _END, _END])


def action_reward():
    """One state, reward -1 for action 0 and +1 for action 1, terminal."""
    return _table([1, 0, 0, 0], [[-1, 1], [0, 0], [0, 0], [0, 0]], [_END] * 4)


def obs_action():
    """Two start states, reward +1 when the action equals the state index, else -1, terminal."""
    return _table([1, 1, 0, 0], [[1, -1], [-1, 1], [0, 0], [0, 0]], [_END] * 4)


def masked():
    """s0 -> s1 (reward 0); in s1 action 1 is illegal (reward -10 if ever taken), action 0 gives 1."""
    mask = [[True, True], [True, False], [True, True], [True, True]]
    return _table([1, 0, 0, 0], [[0, 0], [1, -10], [0, 0], [0, 0]], [[1, 1], _END, _END, _END], mask=mask)


def memory():
    """Needs 2 stacked frames: start A or B (seen), then C (same obs for both) where the rewarded
    action is 0 after A and 1 after B. Optimal return 1; without memory the best is 0."""
    obs = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]]
    return _table([1, 1, 0, 0], [[0, 0], [0, 0], [1, -1], [-1, 1]], [[2, 2], [3, 3], _END, _END], obs=obs)


def endless(max_steps: int = 8):
    """s0 -> s0 with reward 1 forever, cut by the time limit: with bootstrapping through the
    truncation Q = 1 / (1 - gamma); treating the time-out as terminal gives less."""
    return _table([1, 0, 0, 0], [[1, 1], [0, 0], [0, 0], [0, 0]], [[0, 0], _END, _END, _END], max_steps=max_steps)


DISCRETE_PROBES = {
    "constant_reward": constant_reward,
    "obs_reward": obs_reward,
    "two_step": two_step,
    "action_reward": action_reward,
    "obs_action": obs_action,
    "masked": masked,
    "memory": memory,
    "endless": endless,
}


def q_star(params: DiscreteProbeParams, gamma: float, iters: int = 64) -> np.ndarray:
    """Optimal Q-values (S, N) of a discrete probe by value iteration over legal actions
    (terminal transitions do not bootstrap; the time limit is ignored)."""
    r = np.asarray(params.reward, np.float64)
    ns = np.asarray(params.next_state)
    mask = np.asarray(params.mask)
    q = np.zeros_like(r)
    for _ in range(iters):
        v = np.where(mask, q, -np.inf).max(axis=1)
        boot = np.where(ns >= 0, v[np.clip(ns, 0, None)], 0.0)
        q = r + gamma * boot
    return q


# ---------------------------------------------------------------------------------------------
# Continuous-action probe
# ---------------------------------------------------------------------------------------------
@struct.dataclass
class ContinuousProbeParams:
    weight: jax.Array  # (K, D) normalised target = clip(W obs + b, -1, 1)
    bias: jax.Array  # (K,)
    goal_radius: jax.Array  # () normalised distance counted as a GOAL


@struct.dataclass
class ObsState:
    obs: jax.Array  # (A, D)


class ContinuousProbeEnv:
    """One-step episodes with a known optimal continuous action ``optimal_action(obs)``."""

    def __init__(self, num_agents: int = 1, obs_dim: int = 2, low: Sequence[float] = (-1.0, -1.0), high: Sequence[float] = (1.0, 1.0)):
        self.num_agents, self.obs_dim = num_agents, obs_dim
        self.low = np.asarray(low, np.float32)
        self.high = np.asarray(high, np.float32)
        if self.low.shape != self.high.shape or self.low.ndim != 1 or np.any(self.low >= self.high):
            raise ValueError(f"low/high must be equal-length vectors with low < high, got {low}, {high}")
        self.act_dim = self.low.shape[0]

    def default_params(self):
        k, d = self.act_dim, self.obs_dim
        w = np.zeros((k, d), np.float32)
        w[np.arange(k), np.arange(k) % d] = 0.5
        return ContinuousProbeParams(weight=jnp.asarray(w), bias=jnp.linspace(-0.3, 0.3, k, dtype=jnp.float32), goal_radius=jnp.float32(0.1))

    def action_space(self, params=None):
        return spaces.Box(self.low, self.high, (self.num_agents, self.act_dim))

    def observation_space(self, params=None):
        return spaces.Box(-1.0, 1.0, (self.num_agents, self.obs_dim))

    def _obs(self, key):
        return jax.random.uniform(key, (self.num_agents, self.obs_dim), jnp.float32, -1.0, 1.0)

    def reset(self, key, params):
        o = self._obs(key)
        return o, ObsState(obs=o)

    def optimal_action(self, obs, params):
        """Known optimal action (raw units) for observations ``(..., D)``."""
        u = jnp.clip(obs @ params.weight.T + params.bias, -1.0, 1.0)
        return self.low + (u + 1.0) * 0.5 * (self.high - self.low)

    def step(self, key, state, action, params):
        half = 0.5 * (self.high - self.low)
        err = (jnp.asarray(action, jnp.float32) - self.optimal_action(state.obs, params)) / half
        r = -jnp.mean(err**2, axis=-1)
        hit = jnp.all(jnp.abs(err) <= params.goal_radius)
        obs = self._obs(key)
        ones = jnp.ones((self.num_agents,), jnp.int32)
        info = {
            "final_obs": state.obs,
            "status": jnp.where(hit, GOAL, CAPTURED).astype(jnp.int32),
            "episode_stats": _stats(jnp.int32(1), ones * hit.astype(jnp.int32), self.num_agents),
            "reward_terms": {"probe": r},
        }
        return obs, ObsState(obs=obs), r, jnp.bool_(True), jnp.bool_(False), info


# ---------------------------------------------------------------------------------------------
# Parameterised-action probe
# ---------------------------------------------------------------------------------------------
@struct.dataclass
class ParamProbeParams:
    bonus: jax.Array  # (T,) reward of each action type
    target: jax.Array  # (P,) raw-unit parameter targets
    penalty: jax.Array  # () weight of the normalised squared parameter error
    goal_radius: jax.Array  # () normalised parameter error counted as a GOAL (with the best type)


class ParamProbeEnv:
    """One-step episodes; action = (type, all parameters); only the chosen type's parameters count.

    Default layout imitates HFO's low level: DASH(power, dir), TURN(dir), KICK(power, dir) with
    rcssserver's ranges, so the learner must handle unequal bounds.
    """

    def __init__(
        self,
        num_agents: int = 1,
        obs_dim: int = 2,
        param_sizes: Sequence[int] = (2, 1, 2),
        low: Sequence[float] = (-100.0, -180.0, -180.0, 0.0, -180.0),
        high: Sequence[float] = (100.0, 180.0, 180.0, 100.0, 180.0),
    ):
        self.num_agents, self.obs_dim = num_agents, obs_dim
        self.param_sizes = tuple(int(p) for p in param_sizes)
        self.low = np.asarray(low, np.float32)
        self.high = np.asarray(high, np.float32)
        if self.low.shape != (sum(self.param_sizes),) or self.high.shape != self.low.shape:
            raise ValueError(f"low/high must have sum(param_sizes)={sum(self.param_sizes)} entries, got {self.low.shape} and {self.high.shape}")
        self.num_types = len(self.param_sizes)
        owner = np.repeat(np.arange(self.num_types), self.param_sizes)
        self._owner = owner  # (P,) type that owns each parameter

    def default_params(self):
        u = np.linspace(-0.5, 0.6, self.low.shape[0]).astype(np.float32)
        target = self.low + (u + 1) * 0.5 * (self.high - self.low)
        bonus = np.linspace(0.0, 1.0, self.num_types).astype(np.float32)[::-1].copy()
        bonus = np.roll(bonus, 1)  # best type is 1
        return ParamProbeParams(bonus=jnp.asarray(bonus), target=jnp.asarray(target), penalty=jnp.float32(4.0), goal_radius=jnp.float32(0.1))

    def action_space(self, params=None):
        a = self.num_agents
        return spaces.Tuple([spaces.Discrete(self.num_types, shape=(a,)), spaces.Box(self.low, self.high, (a, self.low.shape[0]))])

    def observation_space(self, params=None):
        return spaces.Box(-1.0, 1.0, (self.num_agents, self.obs_dim))

    def action_mask(self, state, params=None):
        return jnp.ones((self.num_agents, self.num_types), bool)

    def reset(self, key, params):
        o = jax.random.uniform(key, (self.num_agents, self.obs_dim), jnp.float32, -1.0, 1.0)
        return o, ObsState(obs=o)

    def step(self, key, state, action, params):
        types, prm = action
        types = jnp.asarray(types, jnp.int32)
        half = 0.5 * (self.high - self.low)
        err = ((jnp.asarray(prm, jnp.float32) - params.target) / half) ** 2  # (A, P)
        own = jnp.asarray(self._owner)[None, :] == types[:, None]  # (A, P)
        n_own = jnp.asarray(self.param_sizes, jnp.float32)[types]
        mse = jnp.sum(jnp.where(own, err, 0.0), axis=-1) / n_own
        r = params.bonus[types] - params.penalty * mse
        best = types == jnp.argmax(params.bonus)
        hit = jnp.all(best & (jnp.sqrt(mse) <= params.goal_radius))
        o = jax.random.uniform(key, (self.num_agents, self.obs_dim), jnp.float32, -1.0, 1.0)
        ones = jnp.ones((self.num_agents,), jnp.int32)
        info = {
            "final_obs": state.obs,
            "status": jnp.where(hit, GOAL, CAPTURED).astype(jnp.int32),
            "action_mask": jnp.ones((self.num_agents, self.num_types), bool),
            "final_action_mask": jnp.ones((self.num_agents, self.num_types), bool),
            "episode_stats": _stats(jnp.int32(1), ones * hit.astype(jnp.int32), self.num_agents),
            "reward_terms": {"probe": r},
        }
        return o, ObsState(obs=o), r, jnp.bool_(True), jnp.bool_(False), info


# ---------------------------------------------------------------------------------------------
# Registration
# ---------------------------------------------------------------------------------------------
def _discrete_factory(builder):
    def factory(num_agents: int = 1, **kw):
        return DiscreteProbeEnv(num_agents=num_agents), builder(**kw)

    return factory


def _continuous_factory(num_agents: int = 1, obs_dim: int = 2, low=(-1.0, -1.0), high=(1.0, 1.0)):
    env = ContinuousProbeEnv(num_agents=num_agents, obs_dim=obs_dim, low=low, high=high)
    return env, env.default_params()


def _param_factory(num_agents: int = 1, obs_dim: int = 2, **kw):
    env = ParamProbeEnv(num_agents=num_agents, obs_dim=obs_dim, **kw)
    return env, env.default_params()


for _name, _builder in DISCRETE_PROBES.items():
    register(f"probe/{_name}", _discrete_factory(_builder), overwrite=True)
register("probe/continuous", _continuous_factory, overwrite=True)
register("probe/parameterised", _param_factory, overwrite=True)
