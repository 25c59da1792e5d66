"""gymnasium adapters (NumPy in and out) over the functional JAX environment.

* ``JaxSoccerGymEnv``: one game, gymnasium's single-env contract (no autoreset: ``step_env`` is
  used and the episode ends with terminated / truncated; call ``reset``). A scenario with one
  controlled agent has observations ``(dim,)`` and actions for that agent only; with several
  agents the leading agent axis stays.
* ``JaxSoccerVectorEnv``: N games in one jitted vmapped call with same-step autoreset
  (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``); the pre-reset observations are in
  ``infos["final_obs"]`` with the ``infos["_final_obs"]`` mask, as gymnasium's convention has it.

Spaces: ``Discrete`` for the discrete tables, ``Box`` for continuous actions, ``Tuple(Discrete,
Box)`` for parameterised ones. Observation bounds cover every value the features can take.
``import jaxsoccer`` registers ``jaxsoccer/HFO-<scenario>-v0`` ids for ``gymnasium.make`` and
``gymnasium.make_vec``.
"""
from __future__ import annotations

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium.vector.utils import batch_space

try:
    from gymnasium.vector import AutoresetMode
except ImportError:  # pragma: no cover - gymnasium < 1.1
    AutoresetMode = None

GYM_SCENARIOS = ("1v0", "1v1", "1v2", "2v1", "2v2", "3v3", "4v5", "defense_1v2", "defense_2v2", "empty_goal", "against_keeper")


def _single(space, squeeze: bool):
    """The per-agent gymnasium space of a jaxsoccer space (drop the agent axis when squeezing)."""
    from jaxsoccer import spaces as js

    if isinstance(space, js.Tuple):
        return gymnasium.spaces.Tuple([_single(s, squeeze) for s in space.spaces])
    if isinstance(space, js.Discrete):
        if squeeze:
            return gymnasium.spaces.Discrete(space.n)
        return gymnasium.spaces.MultiDiscrete(np.full(space.shape, space.n))
    low, high = space.low, space.high
    dtype = np.uint8 if np.dtype(space.dtype) == np.uint8 else np.float32
    if squeeze:
        low, high = low[0], high[0]
    return gymnasium.spaces.Box(low.astype(dtype), high.astype(dtype), low.shape, dtype)


def _to_jax_action(action, squeeze: bool, spec):
    if spec.mode in ("low_level", "mid_level", "any"):
        t, p = action
        t = np.asarray(t, np.int32)
        p = np.asarray(p, np.float32)
        if squeeze:
            t, p = t.reshape(1), p.reshape(1, -1)
        return (jnp.asarray(t), jnp.asarray(p))
    if spec.mode == "high_level":
        a = np.asarray(action, np.int32)
        return jnp.asarray(a.reshape(1) if squeeze else a)
    a = np.asarray(action, np.float32)
    return jnp.asarray(a.reshape(1, -1) if squeeze else a)


class JaxSoccerGymEnv(gymnasium.Env):
    """One jaxsoccer game as a gymnasium.Env."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str = "1v0", render_mode=None, **overrides):
        import jaxsoccer

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}; allowed: {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.scenario = scenario
        self.env, self.params = jaxsoccer.make(scenario, **overrides)
        self._squeeze = self.env.num_agents == 1
        self.observation_space = _single(self.env.observation_space(self.params), self._squeeze)
        self.action_space = _single(self.env.action_space(self.params), self._squeeze)
        self._reset = jax.jit(self.env.reset)
        self._step = jax.jit(self.env.step_env)
        self._state = None
        self._status = 0

    def _obs(self, obs):
        o = np.asarray(obs)
        o = o[0] if self._squeeze else o
        return o.astype(self.observation_space.dtype, copy=True)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        key = jax.random.PRNGKey(int(self.np_random.integers(0, 2**31 - 1)))
        obs, self._state = self._reset(key, self.params)
        self._status = 0
        return self._obs(obs), {"status": 0}

    def step(self, action):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        key = jax.random.PRNGKey(int(self.np_random.integers(0, 2**31 - 1)))
        a = _to_jax_action(action, self._squeeze, self.env.action_spec)
        obs, self._state, reward, term, trunc, info = self._step(key, self._state, a, self.params)
        r = np.asarray(reward)
        self._status = int(info["status"])
        out_info = {
            "status": self._status,
            "action_mask": np.asarray(info["action_mask"])[0].copy() if self._squeeze else np.asarray(info["action_mask"]).copy(),
            "last_action_ok": bool(np.asarray(info["last_action_ok"])[0]) if self._squeeze else np.asarray(info["last_action_ok"]).copy(),
        }
        return self._obs(obs), float(r[0]) if self._squeeze else r.astype(np.float32), bool(term), bool(trunc), out_info

    def render(self):
        if self.render_mode != "rgb_array" or self._state is None:
            return None
        from jaxsoccer.render import render_state

        return render_state(jax.device_get(self._state), self.env.layout, status=self._status)


class JaxSoccerVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` jaxsoccer games stepped in one jitted vmapped call (same-step autoreset)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.SAME_STEP if AutoresetMode else "same-step"}

    def __init__(self, scenario: str = "1v0", num_envs: int = 8, render_mode=None, **overrides):
        import jaxsoccer

        if int(num_envs) < 1:
            raise ValueError(f"num_envs = {num_envs} must be >= 1")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.env, self.params = jaxsoccer.make(scenario, **overrides)
        self._squeeze = self.env.num_agents == 1
        self.single_observation_space = _single(self.env.observation_space(self.params), self._squeeze)
        self.single_action_space = _single(self.env.action_space(self.params), self._squeeze)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._reset = jax.jit(jax.vmap(self.env.reset, in_axes=(0, None)))
        self._step = jax.jit(jax.vmap(self.env.step, in_axes=(0, 0, 0, None)))
        self._rng = np.random.default_rng()
        self._state = None

    def _keys(self):
        return jax.random.split(jax.random.PRNGKey(int(self._rng.integers(0, 2**31 - 1))), self.num_envs)

    def _obs(self, obs):
        o = np.asarray(obs)
        return (o[:, 0] if self._squeeze else o).astype(self.single_observation_space.dtype, copy=True)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        obs, self._state = self._reset(self._keys(), self.params)
        return self._obs(obs), {}

    def step(self, actions):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        spec = self.env.action_spec
        if spec.mode in ("low_level", "mid_level", "any"):
            t, p = actions
            t = np.asarray(t, np.int32).reshape(self.num_envs, -1)
            p = np.asarray(p, np.float32).reshape(self.num_envs, self.env.num_agents, -1)
            a = (jnp.asarray(t), jnp.asarray(p))
        elif spec.mode == "high_level":
            a = jnp.asarray(np.asarray(actions, np.int32).reshape(self.num_envs, -1))
        else:
            a = jnp.asarray(np.asarray(actions, np.float32).reshape(self.num_envs, self.env.num_agents, -1))
        obs, self._state, reward, term, trunc, info = self._step(self._keys(), self._state, a, self.params)
        term, trunc = np.asarray(term).copy(), np.asarray(trunc).copy()
        done = term | trunc
        r = np.asarray(reward)
        infos = {"status": np.asarray(info["status"]).copy()}
        if done.any():
            final = self._obs(info["final_obs"])
            infos["final_obs"] = np.array([final[i] if done[i] else None for i in range(self.num_envs)], dtype=object)
            infos["_final_obs"] = done.copy()
        return self._obs(obs), (r[:, 0] if self._squeeze else r).astype(np.float32), term, trunc, infos

    def render(self):
        if self.render_mode != "rgb_array" or self._state is None:
            return None
        from jaxsoccer.render import render_state

        first = jax.tree.map(lambda x: np.asarray(x[0]), self._state)
        return render_state(first, self.env.layout)


def gym_id(scenario: str) -> str:
    return f"jaxsoccer/HFO-{scenario}-v0"


def register_envs():
    """Register ``jaxsoccer/HFO-<scenario>-v0`` for every scenario in GYM_SCENARIOS."""
    for name in GYM_SCENARIOS:
        eid = gym_id(name)
        if eid in gymnasium.registry:
            continue
        gymnasium.register(
            id=eid,
            entry_point="jaxsoccer.wrappers.gymnasium:JaxSoccerGymEnv",
            vector_entry_point="jaxsoccer.wrappers.gymnasium:JaxSoccerVectorEnv",
            kwargs={"scenario": name},
            disable_env_checker=False,
        )
