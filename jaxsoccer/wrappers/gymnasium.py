"""gymnasium adapters (NumPy in and out) over the functional JAX environment.

    import gymnasium, jaxsoccer
    env = gymnasium.make("jaxsoccer/HFO-1v0-v0")                   # one game
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    envs = gymnasium.make_vec("jaxsoccer/HFO-1v1-v0", num_envs=64)  # 64 games, one jitted call

* ``JaxSoccerGymEnv``: one game under gymnasium's single-env contract: no autoreset (the JAX
  ``step_env``; after ``terminated`` / ``truncated`` call ``reset``), ``reset(seed=, options=)``,
  ``step`` returning ``(obs, reward, terminated, truncated, info)`` with a Python ``float`` and
  ``bool`` s, ``render()`` in ``rgb_array`` mode (:func:`jaxsoccer.render.render_state`).
* ``JaxSoccerVectorEnv``: ``num_envs`` games stepped in one jitted, vmapped call with same-step
  autoreset (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``): the pre-reset
  observations are in ``infos["final_obs"]`` (an object array, ``None`` where an env did not end)
  with the ``infos["_final_obs"]`` mask, and the last step's infos in ``infos["final_info"]``, as
  gymnasium's convention has it. Its results equal a ``gymnasium.vector.SyncVectorEnv`` of
  ``JaxSoccerGymEnv`` (same-step autoreset) seeded the same way.

Seeding and keys. ``reset(seed=s)`` seeds gymnasium's ``np_random`` (``super().reset``) and draws
one integer from it for the JAX key; every ``step`` and every unseeded ``reset`` then splits that
key (``key, sub = jax.random.split(key)``, ``sub`` goes to ``env.step_env`` / ``env.reset``), so a
seeded episode is reproducible and equals the pure-JAX rollout driven by the same key chain
(see :func:`initial_key`). The vector env seeds env ``i`` with ``s + i`` (as ``SyncVectorEnv``
does) and its autoreset is an unseeded ``reset`` of that env: a fresh game (``env.reset``), not
the JAX env's next trial of the same game.

Spaces. Observations: ``Box`` float32 of the features (bounds from
:func:`jaxsoccer.game.features.feature_bounds`, covering every value the features can take; an entry
that is constant in a scenario, such as 1v0's nearest-opponent feature, which is always the -2
sentinel, is widened to include the generic [-1, 1] so that no dimension is degenerate), or
``Box`` uint8 ``(84, 84)`` for ``obs="pixels"`` (wrap with
``gymnasium.wrappers.FrameStackObservation(env, 4)`` for seed 002's stacks). Actions:
``Discrete`` for the discrete tables (``actions="high_level"``, the default of every offense
scenario, so ``HFO-1v0-v0`` runs with off-the-shelf DQN code), ``Box`` for the continuous modes
(``dash``, ``move_kick``, in [-1, 1]) and ``Tuple(Discrete, Box)`` for the parameterised ones
(``low_level``, ``mid_level``, ``any``; parameters in HFO's units: power, degrees). Out-of-range
continuous parameters are clipped by the environment, as HFO's server does.

Several controlled agents (e.g. ``offense_agents=2``): the agent axis stays in observations
(``(A, dim)``) and actions (``MultiDiscrete`` / ``(A, k)``); the reward is the agents' mean and
the per-agent rewards are in ``info["agent_rewards"]``.

``info`` (same keys after ``reset`` and ``step``): ``status`` (HFO status, int), ``action_mask``
(legal actions, bool ``(n,)``), ``last_action_ok`` (bool), ``reward_terms`` ({name: float}).

``import jaxsoccer`` registers ``jaxsoccer/HFO-<scenario>-v0`` for every scenario of
:data:`GYM_SCENARIOS` and the skill tasks of :data:`SKILL_GYM_SCENARIOS` (keyword arguments of ``gymnasium.make`` / ``make_vec`` are
``jaxsoccer.make`` overrides, e.g. ``obs="pixels"``, ``actions="low_level"``). There is no
``max_episode_steps``: HFO's own frames-per-trial limit truncates an episode (OUT_OF_TIME).
"""

from __future__ import annotations

from typing import Any, Dict, Optional

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from jaxsoccer import registry
from jaxsoccer.game import rewards
from jaxsoccer.game import spaces as js
from jaxsoccer.render import render_state
from jaxsoccer.sim.sparse import sparse_cond
from jaxsoccer.util.xla import compiler_options

try:
    from gymnasium.vector import AutoresetMode
except ImportError:  # pragma: no cover - gymnasium < 1.1
    AutoresetMode = None

GYM_SCENARIOS = ("1v0", "1v1", "1v2", "2v1", "2v2", "3v3", "4v5", "defense_1v2", "defense_2v2", "empty_goal", "against_keeper")
SKILL_GYM_SCENARIOS = ("skill_go_to_ball", "skill_shoot_to_goal", "skill_shoot_vs_keeper")  # seed 003's skill tasks
PARAMETERISED = ("low_level", "mid_level", "any")
_SEED_HIGH = 2**31 - 1


def gym_id(scenario: str) -> str:
    """The gymnasium id of a scenario: ``jaxsoccer/HFO-<scenario>-v0``."""
    return f"jaxsoccer/HFO-{scenario}-v0"


def initial_key(seed: int) -> jax.Array:
    """The JAX key a ``reset(seed=seed)`` starts from: one draw of gymnasium's seeded ``np_random``.
    The reset uses ``jax.random.split(initial_key(seed))[1]``, step ``t`` the second half of the
    next split, and so on (see the module docstring)."""
    rng, _ = seeding.np_random(seed)
    return jax.random.PRNGKey(int(rng.integers(0, _SEED_HIGH)))


# ---------------------------------------------------------------------------------------------
# spaces and conversions
# ---------------------------------------------------------------------------------------------
def _single_space(space, squeeze: bool, widen_constant: bool = False):
    """The gymnasium space of a jaxsoccer space, without the agent axis when ``squeeze``."""

    if isinstance(space, js.Tuple):
        return gymnasium.spaces.Tuple([_single_space(s, squeeze) for s in space.spaces])
    if isinstance(space, js.Discrete):
        if squeeze:
            return gymnasium.spaces.Discrete(space.n)
        return gymnasium.spaces.MultiDiscrete(np.full(space.shape, space.n, np.int64))
    uint8 = np.dtype(space.dtype) == np.uint8
    low, high = np.asarray(space.low), np.asarray(space.high)
    if squeeze:
        low, high = low[0], high[0]
    if uint8:
        return gymnasium.spaces.Box(0, 255, low.shape, np.uint8)
    low, high = low.astype(np.float32), high.astype(np.float32)
    if widen_constant:
        const = low == high
        low = np.where(const, np.minimum(low, -1.0), low).astype(np.float32)
        high = np.where(const, np.maximum(high, 1.0), high).astype(np.float32)
    return gymnasium.spaces.Box(low, high, low.shape, np.float32)


class _Compiled:
    """The jitted functions of one ``EnvConfig`` (shared by every adapter of that config, so that
    e.g. a ``SyncVectorEnv`` of N adapters compiles once)."""

    def __init__(self, env):
        self.env = env

        def reset(key, params):
            key, sub = jax.random.split(key)
            obs, state = env.reset(sub, params)
            return key, obs, state, self._info(env, state, None, None, params)

        def step(key, state, action, params):
            key, sub = jax.random.split(key)
            obs, state, reward, term, trunc, info = env.step_env(sub, state, action, params)
            return key, obs, state, reward, term, trunc, self._info(env, state, info, reward, params)

        def step_autoreset(key, state, action, params):
            # step, then (only where the episode ended) an unseeded reset continuing the key chain:
            # exactly what SyncVectorEnv does with JaxSoccerGymEnv in same-step mode

            key, obs, state, reward, term, trunc, info = step(key, state, action, params)

            def do_reset(x):
                return reset(x[0], x[4])

            def keep(x):
                return x[:4]

            out = sparse_cond(term | trunc, do_reset, keep, (key, obs, state, info, params), dense=env.cfg.differentiable)
            return out[:3] + (reward, term, trunc, obs, info, out[3])

        vstep = jax.vmap(step_autoreset, in_axes=(0, 0, 0, None))

        def vreset(keys, params, mask, state):
            keys2, obs, new, info = jax.vmap(reset, in_axes=(0, None))(keys, params)
            if state is None:
                return keys2, obs, new, info

            def sel(a, b):
                return jnp.where(mask.reshape(mask.shape + (1,) * (a.ndim - 1)), a, b)

            # envs outside the mask keep their state and report its current observation and infos
            old_obs = jax.vmap(lambda s: env.observe(s, params))(state)
            old_info = jax.vmap(lambda s: self._info(env, s, None, None, params))(state)
            return (sel(keys2, keys), sel(obs, old_obs), jax.tree.map(sel, new, state), jax.tree.map(sel, info, old_info))

        opts = compiler_options() or None
        self.reset = jax.jit(reset, compiler_options=opts)
        self.step = jax.jit(step, compiler_options=opts)
        self.vreset = jax.jit(vreset, compiler_options=opts)
        self.vstep = jax.jit(vstep, compiler_options=opts)

    @staticmethod
    def _info(env, state, info, reward, params):
        mask = env.action_mask(state, params)
        if info is None:
            status = jnp.int32(0)
            ok = state.last_action_ok
            terms = {n: jnp.zeros((env.num_agents,), jnp.float32) for n in _term_names(env)}
            limits = (jnp.asarray(False), jnp.asarray(False))
        else:
            status, ok, terms = info["status"], info["last_action_ok"], info["reward_terms"]
            limits = (info["frame_limit"], info["untouched_limit"])
        return {
            "status": status,
            "action_mask": mask,
            "last_action_ok": ok,
            "reward_terms": {n: jnp.asarray(v, jnp.float32) for n, v in terms.items()},
            "frame_limit": limits[0],
            "untouched_limit": limits[1],
        }


def _term_names(env):
    return tuple(rewards.term_names(env.cfg.reward))


_COMPILED: Dict[Any, _Compiled] = {}


def _compiled(env) -> _Compiled:
    key = env.cfg
    if key not in _COMPILED:
        _COMPILED[key] = _Compiled(env)
    return _COMPILED[key]


class _Adapter:
    """What the single and the vector adapter share: the env, spaces and conversions."""

    def _setup(self, scenario, overrides):
        if not isinstance(scenario, str):
            raise ValueError(f"scenario must be a registered scenario name, got {scenario!r}")
        self.scenario = scenario
        env, self.params = registry.make(scenario, **overrides)
        self._fns = _compiled(env)
        self.env = self._fns.env  # the cached env of this config (same cfg, same behaviour)
        self.num_agents = int(env.num_agents)
        if self.num_agents < 1:
            raise ValueError(f"scenario {scenario!r} has no controlled player")
        self._squeeze = self.num_agents == 1
        self._spec = env.action_spec
        self._obs_space = _single_space(env.observation_space(self.params), self._squeeze, widen_constant=True)
        self._act_space = _single_space(env.action_space(self.params), self._squeeze)
        self._term_names = _term_names(env)

    # one env's action (gymnasium form) -> arrays of the JAX env (with the agent axis)
    def _action_arrays(self, action):
        A, spec = self.num_agents, self._spec
        if spec.mode in PARAMETERISED:
            if not isinstance(action, (tuple, list)) or len(action) != 2:
                raise ValueError(f"{spec.mode} actions are a tuple (action type, parameters), got {action!r}")
            t, p = action
            t = self._discrete(t, spec.num_discrete, "action type")
            p = self._continuous(p, self._act_space.spaces[1].shape)
            return t, p.reshape(A, -1)
        if spec.mode == "high_level":
            return self._discrete(action, spec.num_discrete, "action")
        return self._continuous(action, self._act_space.shape).reshape(A, -1)

    def _discrete(self, a, n, what):
        arr = np.asarray(a)
        shape = () if self._squeeze else (self.num_agents,)
        if arr.shape != shape or arr.dtype.kind not in "iub":
            raise ValueError(f"{what} must be {'an integer' if self._squeeze else f'{shape} integers'} in 0..{n - 1}, got {a!r}")
        if np.any((arr < 0) | (arr >= n)):
            raise ValueError(
                f"{what} {arr.tolist()} out of range 0..{n - 1}" + (f" ({', '.join(self.env.action_names)})" if self._spec.mode == "high_level" else "")
            )
        return arr.astype(np.int32).reshape(self.num_agents)

    def _continuous(self, a, shape):
        arr = np.asarray(a, dtype=np.float32)
        if arr.shape != tuple(shape):
            raise ValueError(f"continuous action must have shape {tuple(shape)}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"continuous action must be finite, got {arr.tolist()}")
        return arr

    def _obs(self, obs, axis_agent: int):
        o = np.asarray(obs)
        if self._squeeze:
            o = np.take(o, 0, axis=axis_agent)
        return np.array(o, dtype=self._obs_space.dtype, copy=True)


# ---------------------------------------------------------------------------------------------
# the single env
# ---------------------------------------------------------------------------------------------
class JaxSoccerGymEnv(_Adapter, gymnasium.Env):
    """One jaxsoccer game as a ``gymnasium.Env`` (see the module docstring).

    ``JaxSoccerGymEnv(scenario="1v0", render_mode=None, **overrides)``: ``overrides`` go to
    ``jaxsoccer.make`` (``obs``, ``actions``, ``action_set``, ``reward``, ``frames_per_trial`` ...).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str = "1v0", render_mode: Optional[str] = None, **overrides):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}; allowed: {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self._setup(scenario, overrides)
        self.observation_space = self._obs_space
        self.action_space = self._act_space
        self._key = None
        self._state = None
        self._status = 0

    def _host_info(self, info, reward=None) -> Dict[str, Any]:
        info = jax.device_get(info)
        sq = self._squeeze
        out = {
            "status": int(info["status"]),
            "action_mask": np.array(info["action_mask"][0] if sq else info["action_mask"], dtype=bool),
            "last_action_ok": bool(info["last_action_ok"][0]) if sq else np.array(info["last_action_ok"], bool),
            "reward_terms": {n: (float(v[0]) if sq else np.array(v, np.float32)) for n, v in info["reward_terms"].items()},
            "frame_limit": bool(info["frame_limit"]),
            "untouched_limit": bool(info["untouched_limit"]),
        }
        if not sq:
            out["agent_rewards"] = np.zeros(self.num_agents, np.float32) if reward is None else np.array(reward, np.float32)
        return out

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if options:
            raise ValueError(f"reset options {sorted(options)} are not supported (jaxsoccer's reset takes none)")
        super().reset(seed=seed)
        if seed is not None or self._key is None:
            self._key = jax.random.PRNGKey(int(self.np_random.integers(0, _SEED_HIGH)))
        self._key, obs, self._state, info = self._fns.reset(self._key, self.params)
        self._status = 0
        return self._obs(obs, 0), self._host_info(info)

    def step(self, action):
        if self._state is None:
            raise RuntimeError("the env is not reset (or was closed): call reset() before step()")
        a = self._action_arrays(action)
        self._key, obs, self._state, reward, term, trunc, info = self._fns.step(self._key, self._state, a, self.params)
        reward = np.asarray(reward)
        info = self._host_info(info, reward)
        self._status = info["status"]
        r = float(reward[0]) if self._squeeze else float(np.mean(reward))
        return self._obs(obs, 0), r, bool(term), bool(trunc), info

    def close(self):
        """Release the game: ``step`` raises until the next ``reset``."""
        self._state = None
        super().close()

    @property
    def state(self):
        """The current JAX ``EnvState`` (for rendering, analysis or ``env.reset_to``)."""
        return self._state

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make()")
            return None
        if self._state is None:
            return None

        return render_state(jax.device_get(self._state), self.env.layout, status=self._status)


# ---------------------------------------------------------------------------------------------
# the vector env
# ---------------------------------------------------------------------------------------------
def _batch_info(info, mask):
    """Host copy of batched infos in gymnasium's convention: each key ``k`` with its ``_k`` mask.
    dtypes follow ``SyncVectorEnv``'s (Python ints -> int64, floats -> float64)."""
    out = {}
    for k, v in info.items():
        if isinstance(v, dict):
            out[k] = _batch_info(v, mask)
        else:
            out[k] = np.asarray(v)
        out[f"_{k}"] = mask.copy()
    return out


class JaxSoccerVectorEnv(_Adapter, gymnasium.vector.VectorEnv):
    """``num_envs`` jaxsoccer games stepped in one jitted vmapped call (same-step autoreset)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.SAME_STEP if AutoresetMode else "same-step"}

    def __init__(self, scenario: str = "1v0", num_envs: int = 8, render_mode: Optional[str] = None, **overrides):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} must be an integer >= 1")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}; allowed: {self.metadata['render_modes']} or None")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._setup(scenario, overrides)
        self.single_observation_space = self._obs_space
        self.single_action_space = self._act_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._keys = None
        self._state = None
        self._status = np.zeros(self.num_envs, np.int64)

    # gymnasium-form batched actions -> JAX arrays (E, A, ...)
    def _batched_actions(self, actions):
        E, A, spec = self.num_envs, self.num_agents, self._spec
        if spec.mode in PARAMETERISED:
            if not isinstance(actions, (tuple, list)) or len(actions) != 2:
                raise ValueError(f"{spec.mode} actions are a tuple (types ({E},...), parameters ({E}, ...)), got {type(actions).__name__}")
            t = self._check_discrete(actions[0], spec.num_discrete)
            p = self._check_box(actions[1], self.single_action_space.spaces[1].shape)
            return jnp.asarray(t), jnp.asarray(p.reshape(E, A, -1))
        if spec.mode == "high_level":
            return jnp.asarray(self._check_discrete(actions, spec.num_discrete))
        return jnp.asarray(self._check_box(actions, self.single_action_space.shape).reshape(E, A, -1))

    def _check_discrete(self, a, n):
        arr = np.asarray(a)
        shape = (self.num_envs,) if self._squeeze else (self.num_envs, self.num_agents)
        if arr.shape != shape or arr.dtype.kind not in "iub":
            raise ValueError(f"discrete actions must be integers of shape {shape}, got {arr.dtype} {arr.shape}")
        if np.any((arr < 0) | (arr >= n)):
            raise ValueError(f"discrete actions out of range 0..{n - 1}: {arr.tolist()}")
        return arr.astype(np.int32).reshape(self.num_envs, self.num_agents)

    def _check_box(self, a, single_shape):
        arr = np.asarray(a, np.float32)
        shape = (self.num_envs,) + tuple(single_shape)
        if arr.shape != shape:
            raise ValueError(f"continuous actions must have shape {shape}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("continuous actions must be finite")
        return arr

    def _seed_keys(self, seed):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset(seed=...) needs one seed per env ({self.num_envs}), got {len(seeds)}")
        keys = []
        for s in seeds:
            rng, _ = seeding.np_random(s)
            keys.append(jax.random.PRNGKey(int(rng.integers(0, _SEED_HIGH))))
        return seeds, jnp.stack(keys)

    def reset(self, *, seed=None, options: Optional[dict] = None):
        """Reset all envs (or those of ``options["reset_mask"]``). ``seed``: an int (env ``i`` gets
        ``seed + i``, like ``SyncVectorEnv``), a list of one seed per env, or None (continue each
        env's key chain; fresh entropy the first time)."""
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise ValueError(f"reset options {sorted(options)} are not supported; allowed: 'reset_mask'")
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
            if self._state is None:
                raise ValueError("reset with a reset_mask needs a previous full reset")
        if seed is not None or self._keys is None:
            seeds, keys = self._seed_keys(seed)
            if self._keys is not None and mask is not None:
                keys = jnp.where(jnp.asarray(mask)[:, None], keys, self._keys)
        else:
            keys = self._keys
        if mask is None:
            self._keys, obs, self._state, info = self._fns.vreset(keys, self.params, None, None)
            m = np.ones(self.num_envs, bool)
        else:
            self._keys, obs, self._state, info = self._fns.vreset(keys, self.params, jnp.asarray(mask), self._state)
            m = mask.copy()
        info = jax.device_get(info)
        self._status = np.where(m, 0, self._status)
        return self._obs(obs, 1), self._infos(info, m)

    def _infos(self, info, mask):
        sq = self._squeeze
        out = {
            "status": np.asarray(info["status"], np.int64),
            "action_mask": np.asarray(info["action_mask"][:, 0] if sq else info["action_mask"], bool),
            "last_action_ok": np.asarray(info["last_action_ok"][:, 0] if sq else info["last_action_ok"], bool),
            "reward_terms": {n: (np.asarray(v[:, 0], np.float64) if sq else np.asarray(v, np.float32)) for n, v in info["reward_terms"].items()},
            "frame_limit": np.asarray(info["frame_limit"], bool),
            "untouched_limit": np.asarray(info["untouched_limit"], bool),
        }
        return _batch_info(out, mask)

    def step(self, actions):
        if self._state is None:
            raise RuntimeError("the env is not reset (or was closed): call reset() before step()")
        a = self._batched_actions(actions)
        self._keys, obs, self._state, reward, term, trunc, final_obs, info, merged = self._fns.vstep(self._keys, self._state, a, self.params)
        obs, reward, term, trunc, final_obs, info, merged = jax.device_get((obs, reward, term, trunc, final_obs, info, merged))
        term, trunc = np.array(term, bool), np.array(trunc, bool)
        done = term | trunc
        reward = np.asarray(reward, np.float64)
        rew = reward[:, 0] if self._squeeze else reward.mean(axis=1)
        # ``merged``: the infos of the step, with the reset infos for the envs that were reset
        infos = self._infos(merged, np.ones(self.num_envs, bool))
        if not self._squeeze:
            infos["agent_rewards"] = np.where(done[:, None], 0.0, reward).astype(np.float32)
            infos["_agent_rewards"] = np.ones(self.num_envs, bool)
        if done.any():
            fo = self._obs(final_obs, 1)
            arr = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                arr[i] = fo[i].copy()
            infos["final_obs"], infos["_final_obs"] = arr, done.copy()
            fi = self._infos(info, done)
            _zero_unmasked(fi, done)
            if not self._squeeze:
                fi["agent_rewards"] = np.where(done[:, None], reward, 0.0).astype(np.float32)
                fi["_agent_rewards"] = done.copy()
            infos["final_info"], infos["_final_info"] = fi, done.copy()
        self._status = np.where(done, 0, infos["status"])
        return self._obs(obs, 1), rew, term, trunc, infos

    def render(self):
        """A tuple of RGB frames, one per env (like ``SyncVectorEnv``)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._state is None:
            return None

        st = jax.device_get(self._state)
        return tuple(render_state(jax.tree.map(lambda x: x[i], st), self.env.layout, status=int(self._status[i])) for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        self._state = None


def _zero_unmasked(info, mask):
    """Entries of envs outside ``mask`` hold zeros, as ``SyncVectorEnv``'s ``_add_info`` leaves them."""
    for k, v in list(info.items()):
        if k.startswith("_"):
            continue
        if isinstance(v, dict):
            _zero_unmasked(v, mask)
        else:
            info[k] = np.where(mask.reshape(mask.shape + (1,) * (v.ndim - 1)), v, np.zeros_like(v))


# ---------------------------------------------------------------------------------------------
# registration
# ---------------------------------------------------------------------------------------------
def register_envs():
    """Register ``jaxsoccer/HFO-<scenario>-v0`` for every scenario in :data:`GYM_SCENARIOS` and
    :data:`SKILL_GYM_SCENARIOS`."""
    for name in GYM_SCENARIOS + SKILL_GYM_SCENARIOS:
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


__all__ = ["JaxSoccerGymEnv", "JaxSoccerVectorEnv", "GYM_SCENARIOS", "SKILL_GYM_SCENARIOS", "gym_id", "initial_key", "register_envs"]
