"""The training loop as one compiled program: ``make_train(config) -> Trainer``.

``trainer(key, hparams)`` (= ``trainer.train``) runs the whole budget: an outer ``lax.scan`` over
log chunks, each an inner ``lax.scan`` over *iterations*; an iteration is ``train_every``
vectorised env steps (``num_envs`` envs via ``vmap``) followed by ``gradient_steps`` updates.
Per chunk it returns a small dict of scalars (goal rate, episode return and length, HFO status
counts, loss, Q mean, epsilon, env steps, ...), so metric memory stays bounded.

``trainer.init`` / ``trainer.chunk`` expose the same pieces so Python can drive the run chunk by
chunk (progress bar, checkpoints, resume); ``trainer.batched(name)`` gives the jitted versions
vmapped over ``(grid point, seed)``. The Trainer is cached per static config
(:func:`make_train`), and jitted functions are cached per Trainer, so repeated calls (tests,
chunks) never recompile. Everything is pure: one key in, identical results out.

Use every core: the batched functions split their runs over the local devices (on CPU, ``import
jaxsoccer`` makes one device per core): the seeds axis when the device count divides it, else the
grid points, else (e.g. one run, env with scripted players) the ``num_envs`` axis of every env step
(the learner then runs replicated), else nothing; see :mod:`jaxsoccer.util.parallel`. Results equal the
unsplit program's (float sums may differ in the last bits). ``JAXSOCCER_SHARD=0`` (or
``batched(name, shard=False)``) keeps every program on one device.

Pixel observations (uint8 frames) stay uint8 in the frame stacks and the replay (which stores
single frames and rebuilds the stacks by index, see :mod:`jaxsoccer.algos.buffer`); image torsos
scale them to [0, 1]. Feature vectors are float32.

Multi-agent envs (A > 1): every controlled agent is its own transition stream through one shared
network (parameter sharing); the replay stores per-agent transitions.
"""

from __future__ import annotations

import copy
import functools
import inspect
import math
from typing import Any, Callable, Dict, Optional

import jax
import jax.numpy as jnp
from flax import struct

from jaxsoccer import registry
from jaxsoccer.algos import apg, common, demonstrations, networks
from jaxsoccer.algos import buffer as B
from jaxsoccer.algos import config as C
from jaxsoccer.algos import hparams as H
from jaxsoccer.algos.compiled import Compiled
from jaxsoccer.algos.ddpg import DDPG
from jaxsoccer.algos.dqn import DQN
from jaxsoccer.algos.evaluation import greedy_rollout
from jaxsoccer.algos.pqn import PQN, Rollout
from jaxsoccer.game import spaces
from jaxsoccer.util import parallel
from jaxsoccer.util.xla import compiler_options, dot_only_library_fusions


@struct.dataclass
class RunnerState:
    env_state: Any  # (E, ...)
    stack: jax.Array  # (E, A, k, *obs_shape) frame stacks of the current observations
    mask: jax.Array  # (E, A, M) legal actions now (M = 1 placeholder when the env has none)
    t: jax.Array  # (E,) int32 step of the current observation within its episode
    ep_return: jax.Array  # (E, A) float32 running episode return
    noise: jax.Array  # (E, A, noise_dim) OU state (zeros otherwise)
    learner: Any
    buffer: B.ReplayBuffer
    success: Optional[B.SuccessBuffer]
    key: jax.Array
    env_steps: jax.Array  # () int32 env steps taken (num_envs per vectorised step)
    demos: Optional[B.ReplayBuffer] = None  # algo.demonstrations' transitions (never overwritten)


class Trainer:
    """Static description of one run (env, learner, loop sizes) and its pure functions."""

    def __init__(self, cfg: C.Config):
        self.cfg = cfg
        a, t = cfg.algo, cfg.train
        self.env, self.env_params = registry.make(cfg.env.scenario, **cfg.env.overrides_dict())
        self.num_agents = int(self.env.num_agents)
        self.E = t.num_envs
        self.k = a.frame_stack
        self.defense = cfg.env.is_defense
        self.action_space = self.env.action_space(self.env_params)
        self._probe_env()
        clip = H.clipping_enabled(cfg)
        norm = self._obs_normaliser() if a.normalise_obs else None
        if a.name in ("dqn", "pqn"):
            if not isinstance(self.action_space, spaces.Discrete):
                raise ValueError(
                    f"algo.name {a.name!r} needs a discrete action space; scenario {cfg.env.scenario!r} has {self.action_space!r} (use algo.name: ddpg)"
                )
            self.learner = (DQN if a.name == "dqn" else PQN)(a, self.action_space.n, self.obs_shape, clip)
        elif a.name == "apg":
            self.env_params = apg.prepare_env(cfg, self.env, self.env_params)
            self.learner = apg.APG(a, self.action_space, self.obs_shape, clip, norm)
        else:
            self.learner = DDPG(a, self.action_space, self.obs_shape, clip, norm)
        self.on_policy = a.name in ("pqn", "apg")  # rollouts instead of a replay (see _rollout_iteration)
        self.rollout_len = a.apg.horizon if a.name == "apg" else a.pqn.rollout_steps
        # loop sizes
        self.steps_per_iter = self.E * (self.rollout_len if self.on_policy else a.train_every)
        updates_per_iter = self.learner.updates_per_iteration if self.on_policy else a.gradient_steps
        self.iters_per_chunk = max(1, math.ceil(t.chunk_env_steps / self.steps_per_iter))
        self.chunk_env_steps = self.iters_per_chunk * self.steps_per_iter
        self.num_chunks = max(1, math.ceil(t.total_env_steps / self.chunk_env_steps))
        self.total_env_steps = self.num_chunks * self.chunk_env_steps
        # gradient updates of the whole run (after learning_starts): the horizon of algo.lr_end
        self.learner.lr_decay_updates = max(1, (self.total_env_steps - a.learning_starts) // self.steps_per_iter * updates_per_iter)
        # the replay keeps the legal mask of each observation only for advantage learning's max
        self.stores_mask = a.name == "dqn" and a.advantage_learning > 0
        self.streams = self.E * self.num_agents
        self.buffer_rows = B.num_rows(a.buffer_size, self.streams)
        self.success_rows = B.num_rows(a.success_replay.capacity, self.E) if a.success_replay.enabled else 0
        self._jit_cache = _JIT_CACHES.setdefault(H.static_key(cfg), {})
        self._env_mesh = None  # set on the copy whose env steps are split over devices (_with_env_mesh)
        # scripted players make env steps costly enough for an env-axis split to pay (parallel.py)
        self.scripted_players = getattr(getattr(self.env, "layout", None), "num_players", 0) > self.num_agents
        demonstrations.check(self)

    # -- env introspection ------------------------------------------------------------------------
    def _obs_normaliser(self):
        """``algo.normalise_obs``: the networks' input map from the observation space's bounds."""
        space = self.env.observation_space(self.env_params)
        if self.obs_dtype == jnp.uint8 or not isinstance(space, spaces.Box):
            raise ValueError(f"algo.normalise_obs needs a feature-vector observation (a Box); scenario {self.cfg.env.scenario!r} has {space!r}")
        return networks.feature_normaliser(space.low, space.high)

    def _probe_env(self):
        key = jax.random.PRNGKey(0)
        obs, st = jax.eval_shape(self.env.reset, key, self.env_params)
        if obs.shape[0] != self.env.num_agents:
            raise ValueError(f"env obs leading axis must be num_agents={self.env.num_agents}, got {obs.shape}")
        self.obs_shape = tuple(obs.shape[1:])
        # pixel observations stay uint8 (stacks, replay); feature vectors are float32
        self.obs_dtype = jnp.uint8 if obs.dtype == jnp.uint8 else jnp.float32
        act = jax.eval_shape(lambda k: self.action_space.sample(k), key)
        out = jax.eval_shape(self.env.step, key, st, act, self.env_params)
        info = out[5]
        self.has_mask = "action_mask" in info
        self.mask_dim = info["action_mask"].shape[-1] if self.has_mask else 1
        self.reward_terms = tuple(sorted(common.info_get(info, "reward_terms", {}).keys()))
        try:
            n_params = len(inspect.signature(self.env.action_mask).parameters) if self.has_mask else 0
        except (TypeError, ValueError):
            n_params = 1
        self._mask_takes_params = n_params >= 2

    def _initial_mask(self, env_state, env_params, n=None):
        if not self.has_mask:
            return jnp.ones((self.E if n is None else n, self.num_agents, 1), bool)
        if self._mask_takes_params:
            return jax.vmap(self.env.action_mask, in_axes=(0, None))(env_state, env_params)
        return jax.vmap(self.env.action_mask)(env_state)

    # -- hyperparameters ----------------------------------------------------------------------------
    def default_hparams(self) -> H.HParams:
        return H.from_config(self.cfg)

    def grid(self):
        """``(points, HParams stacked over the sweep grid)``."""
        return H.grid(self.cfg)

    # -- init -------------------------------------------------------------------------------------
    def _example_row(self, lead):
        a_shape = self.learner.stored_action
        return B.Transition(
            obs=jnp.zeros(lead + self.obs_shape, self.obs_dtype),
            action=jnp.zeros(lead + a_shape.shape, a_shape.dtype),
            reward=jnp.zeros(lead, jnp.float32),
            next_obs=jnp.zeros(lead + self.obs_shape, self.obs_dtype),
            terminated=jnp.zeros(lead, bool),
            truncated=jnp.zeros(lead, bool),
            next_mask=jnp.zeros(lead + (self.mask_dim,), bool),
            t=jnp.zeros(lead, jnp.int32),
            untouched=jnp.zeros(lead, bool),
            mask=jnp.zeros(lead + (self.mask_dim,), bool) if self.stores_mask else None,
        )

    def init(self, key, hp: H.HParams, env_params=None) -> RunnerState:
        """Fresh runner state for one seed: reset envs, init networks and empty replay."""
        env_params = self.env_params if env_params is None else env_params
        k_env, k_learn, k_run = jax.random.split(key, 3)
        obs, env_state = jax.vmap(self.env.reset, in_axes=(0, None))(jax.random.split(k_env, self.E), env_params)
        ls = self.learner.init(k_learn, hp)
        buf = None if self.on_policy else B.init(self._example_row((self.streams,)), self.buffer_rows)
        suc = B.success_init(self._example_row((self.E, self.num_agents)), self.success_rows) if self.success_rows else None
        runner = RunnerState(
            env_state=env_state,
            stack=common.stack_reset(obs.astype(self.obs_dtype), self.k),
            mask=self._initial_mask(env_state, env_params),
            t=jnp.zeros((self.E,), jnp.int32),
            ep_return=jnp.zeros((self.E, self.num_agents), jnp.float32),
            noise=jnp.zeros((self.E, self.num_agents, self.learner.noise_dim), jnp.float32),
            learner=ls,
            buffer=buf,
            success=suc,
            key=k_run,
            env_steps=jnp.int32(0),
        )
        return demonstrations.burn_in(self, runner, env_params)

    # -- one vectorised env step ------------------------------------------------------------------
    def _vstep(self, keys, env_state, action, env_params):
        """``env.step`` vmapped over the envs (split over ``self._env_mesh`` when set)."""
        step = jax.vmap(self.env.step, in_axes=(0, 0, 0, None))
        if self._env_mesh is not None:
            step = parallel.shard_over_envs(step, self._env_mesh)
        return step(keys, env_state, action, env_params)

    def _with_env_mesh(self, mesh):
        t = copy.copy(self)
        t._env_mesh = mesh
        return t

    def _zero_acc(self):
        A = self.num_agents
        acc = {
            "episodes": jnp.int32(0),
            "goals": jnp.int32(0),
            "status": jnp.zeros((common.NUM_STATUS,), jnp.int32),
            "untouched": jnp.int32(0),
            "return_sum": jnp.float32(0),
            "length_sum": jnp.float32(0),
            "player_goals": jnp.zeros((A,), jnp.int32),
            "passes": jnp.zeros((A,), jnp.int32),
            "assists": jnp.zeros((A,), jnp.int32),
            "updates": jnp.int32(0),
            "loss": jnp.float32(0),
            "q_mean": jnp.float32(0),
            "epsilon": jnp.float32(0),
            "reward_terms": {n: jnp.float32(0) for n in self.reward_terms},
        }
        if self.learner.kind == "ddpg":
            acc["actor_q"] = jnp.float32(0)
        return acc

    def env_step(self, runner: RunnerState, keys, hp, env_params, acc):
        """One step of all envs: act, step, store, update stacks and episode statistics."""
        runner, acc, _ = self._env_step(runner, keys, hp, env_params, acc)
        return runner, acc

    def _env_step(self, runner: RunnerState, keys, hp, env_params, acc):
        """:meth:`env_step`, also returning the step's transitions ``(E, A, ...)`` (the replay, when
        there is one, has them already)."""
        act = self._act(runner, keys, hp)
        return self._after_step(runner, act, self._vstep(keys[1:], runner.env_state, act[0], env_params), acc)

    def _act(self, runner: RunnerState, keys, hp):
        """The learner's exploring action: ``(env_action, stored_action, noise, epsilon)``."""
        return self.learner.act(runner.learner, hp, runner.stack, runner.mask, keys[0], runner.env_steps, runner.noise)

    def _env_step_batched(self, runner: RunnerState, keys, hp, env_params, acc):
        """:meth:`_env_step` for runners with leading ``(grid point, seed)`` axes (keys ``(P, S, E +
        1, 2)``, ``hp`` ``(P,)``): acting, storing and statistics vmapped per run, the env step over
        the flat ``P * S * E`` envs (one batching level on the env's large program instead of
        three: the same results, a fraction of the tracing)."""
        P, S = runner.env_steps.shape
        act = _two(self._act, (0, 0, None), (0, 0, 0))(runner, keys, hp)
        flat = lambda x: x.reshape((P * S * self.E,) + x.shape[3:])
        out = self._vstep(flat(keys[:, :, 1:]), jax.tree_util.tree_map(flat, runner.env_state), jax.tree_util.tree_map(flat, act[0]), env_params)
        out = jax.tree_util.tree_map(lambda x: x.reshape((P, S, self.E) + x.shape[1:]), out)
        return _two(self._after_step, 0, 0)(runner, act, out, acc)

    def _after_step(self, runner: RunnerState, act, out, acc):
        """Store, stack and count one env step's outcome ``out`` of the actions ``act``."""
        E, A = self.E, self.num_agents
        env_action, stored, noise, eps = act
        obs, env_state, reward, term, trunc, info = out
        obs = obs.astype(self.obs_dtype)
        reward = reward.astype(jnp.float32)
        done = term | trunc
        status = info["status"].astype(jnp.int32)
        untouched = common.info_get(info, "untouched_limit", jnp.zeros((E,), bool))
        ones = jnp.ones((E, A, 1), bool)
        new_mask = info["action_mask"] if self.has_mask else ones
        final_mask = common.info_get(info, "final_action_mask", new_mask) if self.has_mask else ones
        bcast = lambda x: jnp.broadcast_to(x[:, None], (E, A))
        row = B.Transition(
            obs=runner.stack[:, :, -1],
            action=stored,
            reward=reward * self.cfg.algo.reward_scale,
            next_obs=info["final_obs"].astype(self.obs_dtype),
            terminated=bcast(term),
            truncated=bcast(trunc),
            next_mask=final_mask,
            t=bcast(runner.t),
            untouched=bcast(untouched),
            mask=runner.mask if self.stores_mask else None,
        )
        buf = None if runner.buffer is None else B.add(runner.buffer, jax.tree_util.tree_map(lambda x: x.reshape((E * A,) + x.shape[2:]), row))
        suc = runner.success
        if suc is not None:
            # offense: an episode succeeds with a GOAL; defense: with any end but a goal conceded
            success = (status == common.GOAL) if not self.defense else (status != common.GOAL)
            suc = B.success_add(suc, row, done, success)
        d2 = done[:, None, None]
        stack = jnp.where(d2.reshape((E, 1, 1) + (1,) * len(self.obs_shape)), common.stack_reset(obs, self.k), common.stack_push(runner.stack, obs))
        ep_ret = runner.ep_return + reward
        # statistics of the episodes that ended this step
        stats = common.info_get(info, "episode_stats", {})
        zA = jnp.zeros((E, A), jnp.int32)
        df = done.astype(jnp.float32)
        di = done.astype(jnp.int32)
        length = common.info_get(stats, "length", runner.t + 1).astype(jnp.float32)
        acc = dict(acc)

        def add(name, x):  # keep the accumulator dtypes fixed (also under JAX_ENABLE_X64)
            acc[name] = acc[name] + x.astype(acc[name].dtype)

        add("episodes", jnp.sum(di))
        add("goals", jnp.sum(di * (status == common.GOAL)))
        add("status", jnp.sum(di[:, None] * jax.nn.one_hot(status, common.NUM_STATUS, dtype=jnp.int32), axis=0))
        add("untouched", jnp.sum(untouched.astype(jnp.int32)))
        add("return_sum", jnp.sum(df * jnp.mean(ep_ret, axis=1)))
        add("length_sum", jnp.sum(df * length))
        for name, key in (("player_goals", "goals"), ("passes", "passes"), ("assists", "assists")):
            add(name, jnp.sum(di[:, None] * common.info_get(stats, key, zA).astype(jnp.int32), axis=0))
        terms = common.info_get(info, "reward_terms", {})
        acc["reward_terms"] = {n: acc["reward_terms"][n] + jnp.sum(terms[n]).astype(jnp.float32) for n in self.reward_terms}
        acc["epsilon"] = jnp.asarray(eps, jnp.float32)
        runner = runner.replace(
            env_state=env_state,
            stack=stack,
            mask=new_mask,
            t=jnp.where(done, 0, runner.t + 1),
            ep_return=jnp.where(done[:, None], 0.0, ep_ret),
            noise=jnp.where(d2, 0.0, noise),
            buffer=buf,
            success=suc,
            env_steps=runner.env_steps + E,
        )
        return runner, acc, row

    def update_step(self, runner: RunnerState, keys, hp, acc):
        """One (masked until ``learning_starts``) gradient update from the replay."""
        a = self.cfg.algo
        batch = B.sample(runner.buffer, keys[0], a.batch_size, self.k, a.n_step, hp.gamma)
        if runner.success is not None:
            sb = B.success_sample(runner.success, keys[1], a.batch_size, self.k, a.n_step, hp.gamma)
            batch = B.mix(keys[2], batch, sb, hp.success_prob, B.success_total(runner.success) > 0)
        batch = demonstrations.mix(self, runner, keys[-1], batch, hp.gamma)
        new_ls, info = self.learner.update(runner.learner, hp, batch)
        ready = (runner.env_steps >= a.learning_starts) & (runner.buffer.size > 0)
        ls = common.tree_where(ready, new_ls, runner.learner)
        acc = dict(acc)
        acc["updates"] = acc["updates"] + ready.astype(jnp.int32)
        for k in info:
            acc[k] = acc[k] + jnp.where(ready, info[k], 0.0).astype(jnp.float32)
        return runner.replace(learner=ls), acc

    def _rollout_iteration(self, hp, env_params, carry, _):
        """On-policy (PQN): ``rollout_steps`` env steps, then the learner's update on the rollout;
        APG: the gradient of the segment's return through the env steps, then one step along it."""
        runner, acc = carry
        runner, step_keys, upd_key = self._iteration_keys(runner)
        if self.learner.kind == "apg":
            return apg.segment_update(self, hp, env_params, runner, acc, step_keys), None

        def one_step(c, k):
            stack = c[0].stack
            r, a, row = self._env_step(c[0], k, hp, env_params, c[1])
            return (r, a), (stack, row)

        (runner, acc), (stacks, rows) = jax.lax.scan(one_step, (runner, acc), step_keys)
        return self._rollout_update(hp, runner, acc, stacks, rows, upd_key), None

    def _rollout_update(self, hp, runner, acc, stacks, rows, key):
        """The learner's update on a rollout (``stacks`` and ``rows`` with a leading step axis)."""
        ro = Rollout(
            stack=stacks,
            action=rows.action,
            reward=rows.reward,
            next_obs=rows.next_obs,
            next_mask=rows.next_mask,
            terminated=rows.terminated,
            truncated=rows.truncated,
            untouched=rows.untouched,
        )
        new_ls, info = self.learner.update(runner.learner, hp, ro, key)
        ready = runner.env_steps >= self.cfg.algo.learning_starts
        acc = dict(acc)
        acc["updates"] = acc["updates"] + jnp.where(ready, self.learner.updates_per_iteration, 0).astype(jnp.int32)
        for k in info:
            acc[k] = acc[k] + jnp.where(ready, info[k], 0.0).astype(jnp.float32)
        return runner.replace(learner=common.tree_where(ready, new_ls, runner.learner)), acc

    def _iteration_keys(self, runner: RunnerState):
        """One iteration's keys of a run: ``(runner with its next key, env-step keys (steps, E + 1,
        2), update keys)``; the same stream as :meth:`_iteration` / :meth:`_rollout_iteration` draw."""
        E = self.E
        steps = self.rollout_len if self.on_policy else self.cfg.algo.train_every
        extra = 1 if self.on_policy else self.cfg.algo.gradient_steps * 3
        key, sub = jax.random.split(runner.key)
        keys = jax.random.split(sub, steps * (E + 1) + extra)
        step_keys = keys[: steps * (E + 1)].reshape((steps, E + 1) + keys.shape[1:])
        upd = keys[-1] if self.on_policy else keys[steps * (E + 1) :].reshape((extra // 3, 3) + keys.shape[1:])
        return runner.replace(key=key), step_keys, upd

    def _iteration_batched(self, hp, env_params, carry, _):
        """:meth:`_iteration` for ``(grid point, seed)``-batched runners, env steps over the flat batch."""
        runner, acc = carry
        runner, step_keys, upd_keys = _two(self._iteration_keys, 0, 0)(runner)
        step_keys = jnp.moveaxis(step_keys, 2, 0)  # (steps, P, S, E + 1, 2)

        def one_step(c, k):
            stack = c[0].stack
            r, a, row = self._env_step_batched(c[0], k, hp, env_params, c[1])
            return (r, a), (stack, row)

        if self.learner.kind == "apg":  # each run differentiates its own segment
            upd = lambda r, a, k, h: apg.segment_update(self, h, env_params, r, a, k)
            return _two(upd, (0, 0, 0, None), 0)(runner, acc, jnp.moveaxis(step_keys, 0, 2), hp), None
        if self.on_policy:
            (runner, acc), (stacks, rows) = jax.lax.scan(one_step, (runner, acc), step_keys)
            per_run = lambda x: jnp.moveaxis(x, 0, 2)  # the step axis after (P, S)
            stacks, rows = jax.tree_util.tree_map(per_run, (stacks, rows))
            upd = lambda r, a, st, ro, k, h: self._rollout_update(h, r, a, st, ro, k)
            return _two(upd, (0, 0, 0, 0, 0, None), 0)(runner, acc, stacks, rows, upd_keys, hp), None
        if step_keys.shape[0] == 1:
            runner, acc, _ = self._env_step_batched(runner, step_keys[0], hp, env_params, acc)
        else:
            (runner, acc), _ = jax.lax.scan(one_step, (runner, acc), step_keys)

        def updates(r, k, h, a):
            if k.shape[0] == 1:
                return self.update_step(r, k[0], h, a)
            (r, a), _ = jax.lax.scan(lambda c, kk: (self.update_step(c[0], kk, h, c[1]), None), (r, a), k)
            return r, a

        return _two(updates, (0, 0, None, 0), 0)(runner, upd_keys, hp, acc), None

    def _iteration(self, hp, env_params, carry, _):
        if self.on_policy:
            return self._rollout_iteration(hp, env_params, carry, _)
        runner, acc = carry
        te, gs = self.cfg.algo.train_every, self.cfg.algo.gradient_steps
        runner, step_keys, upd_keys = self._iteration_keys(runner)

        def one_step(c, k):
            return self.env_step(c[0], k, hp, env_params, c[1]), None

        def one_update(c, k):
            return self.update_step(c[0], k, hp, c[1]), None

        if te == 1:
            runner, acc = self.env_step(runner, step_keys[0], hp, env_params, acc)
        else:
            (runner, acc), _ = jax.lax.scan(one_step, (runner, acc), step_keys)
        if gs == 1:
            runner, acc = self.update_step(runner, upd_keys[0], hp, acc)
        else:
            (runner, acc), _ = jax.lax.scan(one_update, (runner, acc), upd_keys)
        return (runner, acc), None

    def _finalize(self, acc, runner):
        eps_n = jnp.maximum(acc["episodes"], 1).astype(jnp.float32)
        has = acc["episodes"] > 0
        nan = jnp.float32(jnp.nan)
        upd = jnp.maximum(acc["updates"], 1).astype(jnp.float32)
        steps = float(self.chunk_env_steps * self.num_agents)
        m = {
            "env_steps": runner.env_steps,
            "episodes": acc["episodes"],
            "goals": acc["goals"],
            "goal_rate": jnp.where(has, acc["goals"] / eps_n, nan),
            "episode_return": jnp.where(has, acc["return_sum"] / eps_n, nan),
            "episode_length": jnp.where(has, acc["length_sum"] / eps_n, nan),
            "epsilon": acc["epsilon"],
            "updates": acc["updates"],
            "loss": jnp.where(acc["updates"] > 0, acc["loss"] / upd, nan),
            "q_mean": jnp.where(acc["updates"] > 0, acc["q_mean"] / upd, nan),
        }
        if "actor_q" in acc:
            m["actor_q"] = jnp.where(acc["updates"] > 0, acc["actor_q"] / upd, nan)
        for i, name in enumerate(common.STATUS_NAMES):
            m[f"status_{name}"] = acc["status"][i]
        # OUT_OF_TIME by its two rules: the untouched-ball rule and (the rest) the frame limit
        m["out_of_time_untouched"] = acc["untouched"]
        m["out_of_time_frame_limit"] = acc["status"][common.STATUS_NAMES.index("OUT_OF_TIME")] - acc["untouched"]
        for name in ("player_goals", "passes", "assists"):
            for p in range(self.num_agents):
                m[f"{name}_{p}"] = acc[name][p]
        for n in self.reward_terms:
            m[f"reward_{n}"] = acc["reward_terms"][n] / steps
        return m

    # -- chunk / train ------------------------------------------------------------------------------
    def chunk(self, runner: RunnerState, hp: H.HParams, env_params=None):
        """One log chunk (``iters_per_chunk`` iterations): ``(runner, metrics dict of scalars)``."""
        env_params = self.env_params if env_params is None else env_params
        (runner, acc), _ = jax.lax.scan(functools.partial(self._iteration, hp, env_params), (runner, self._zero_acc()), None, length=self.iters_per_chunk)
        return runner, self._finalize(acc, runner)

    def chunk_batched(self, runner: RunnerState, hp: H.HParams, env_params=None):
        """:meth:`chunk` vmapped over ``(grid point, seed)`` (runner leaves ``(P, S, ...)``, ``hp``
        ``(P,)``), with every env step over the flat batch of all runs' envs (the same results)."""
        env_params = self.env_params if env_params is None else env_params
        P, S = runner.env_steps.shape
        acc = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (P, S) + x.shape), self._zero_acc())
        (runner, acc), _ = jax.lax.scan(functools.partial(self._iteration_batched, hp, env_params), (runner, acc), None, length=self.iters_per_chunk)
        return runner, _two(self._finalize, 0, 0)(acc, runner)

    def train(self, key, hp: Optional[H.HParams] = None, env_params=None):
        """The whole run for one seed: ``(runner, metrics with a leading chunk axis)``."""
        hp = self.default_hparams() if hp is None else hp
        env_params = self.env_params if env_params is None else env_params
        runner = self.init(key, hp, env_params)
        return jax.lax.scan(lambda r, _: self.chunk(r, hp, env_params), runner, None, length=self.num_chunks)

    __call__ = train

    def policy_params(self, runner: RunnerState):
        return self.learner.policy_params(runner.learner)

    # -- greedy evaluation ----------------------------------------------------------------------------
    def evaluate(self, policy_params, key, env_params=None, num_envs: int = 100, max_steps: int = 10_000, epsilon: float = 0.0):
        """Greedy (or, with static ``epsilon`` > 0, epsilon-greedy) rollout of ``num_envs`` envs, each
        counted for its *first* episode only (so short episodes are not over-represented). Returns per-env arrays: ``finished`` (bool), ``status``,
        ``untouched`` (an OUT_OF_TIME by the untouched-ball rule),
        ``return`` (mean over agents), ``length``, ``goals``/``passes``/``assists`` ``(num_envs, A)``."""
        one = jax.tree_util.tree_map(lambda x: x[None], (policy_params, key))
        out = greedy_rollout(self, *one, env_params, num_envs, max_steps, epsilon)
        return jax.tree_util.tree_map(lambda x: x[0], out)

    def evaluate_batched(self, policy, keys, env_params=None, num_envs: int = 100, max_steps: int = 10_000, epsilon: float = 0.0):
        """:meth:`evaluate` for policies and keys with leading ``(grid point, seed)`` axes (the same
        results as vmapping it): one ``while_loop`` whose env steps run over the flat batch of every
        (point, seed, env). Vmapping :meth:`evaluate` instead batches the env step's large program
        under two more ``vmap`` levels and a batched loop predicate: on 1v0, 40 s of tracing
        against 6 s."""
        P, S = keys.shape[:2]
        flat = lambda x: x.reshape((P * S,) + x.shape[2:])
        out = greedy_rollout(self, jax.tree_util.tree_map(flat, policy), flat(keys), env_params, num_envs, max_steps, epsilon)
        return jax.tree_util.tree_map(lambda x: x.reshape((P, S) + x.shape[1:]), out)

    # -- jitted, batched versions ---------------------------------------------------------------------
    def batched(self, name: str, *, shard=None, **static):
        """Jitted ``name`` vmapped over (grid point, seed): ``init(keys (P,S,2), hp (P,), env_params)``,
        ``chunk(runner (P,S), hp (P,), env_params)``, ``train(keys, hp, env_params)``,
        ``evaluate(policy (P,S), keys (P,S,2), env_params)`` (static ``num_envs``, ``max_steps``),
        ``train_over_envs(keys (M,S,2), hp (M,), env_params (M,...))`` (several MDPs, one compile).
        ``shard``: how to split the batch over the local devices (``"auto"``/``True``, ``"envs"``,
        ``"off"``/``False``; default ``JAXSOCCER_SHARD``, see :func:`jaxsoccer.util.parallel.shard_setting`)."""
        opts = compiler_options()
        if getattr(getattr(self.learner, "net", None), "layer_norm", False):  # DDPG has no .net
            opts.update(dot_only_library_fusions())
        shard = parallel.shard_setting(shard)
        ck = (name, tuple(sorted(static.items())), self.num_chunks if name.startswith("train") else None, tuple(sorted(opts.items())), shard)
        if ck in self._jit_cache:
            return self._jit_cache[ck]
        # per name: the vmapped function of a trainer, the number of leading batch axes of each
        # argument ((point, seed) = 2, point = 1, unbatched = 0), the env count of its env steps
        if name == "chunk":  # the env steps over the flat batch of every run's envs
            build = lambda t: t.chunk_batched
            axes, envs = (2, 1, 0), self.E
        elif name in ("init", "train", "train_over_envs"):
            method = "init" if name == "init" else "train"
            e_axis = 0 if name == "train_over_envs" else None
            build = lambda t: _two(getattr(t, method), (0, None, None), (0, 0, e_axis))
            axes, envs = (2, 1, 1 if name == "train_over_envs" else 0), (None if name == "init" else self.E)
        elif name == "evaluate":
            build = lambda t: functools.partial(t.evaluate_batched, **static)
            axes, envs = (2, 2, 0), static.get("num_envs", 100)
        elif name == "policy":
            build = lambda t: jax.vmap(jax.vmap(t.policy_params))
            axes, envs = (2,), None
        else:
            raise ValueError(f"unknown batched function {name!r}; allowed: init, chunk, train, train_over_envs, evaluate, policy")
        if shard == "auto" and not self.scripted_players:
            envs = None
        jf = Compiled(
            build(self),
            donate=(0,) if name == "chunk" else (),
            options=opts,
            label=name,
            sharded=None if shard == "off" else (lambda mesh: build(self._with_env_mesh(mesh)), axes, envs),
            cache_key=f"{type(self).__module__}.{type(self).__qualname__}|{H.static_key(self.cfg)}|{ck!r}",
        )
        self._jit_cache[ck] = jf
        return jf


def _two(f, inner, outer):
    """``f`` vmapped over a seed axis (``inner`` in_axes) inside a grid-point axis (``outer``)."""
    return jax.vmap(jax.vmap(f, inner), outer)


_JIT_CACHES: Dict[str, Dict[Any, Callable]] = {}
_TRAINERS: Dict[C.Config, "Trainer"] = {}


def make_train(cfg: C.Config) -> Trainer:
    """The :class:`Trainer` of a config (cached). ``make_train(cfg)(key, hparams)`` trains one seed;
    jitted batched functions are shared by every config with the same :func:`jaxsoccer.algos.hparams.static_key`."""
    if not isinstance(cfg, C.Config):
        raise ValueError(f"make_train needs a jaxsoccer.algos.config.Config, got {type(cfg).__name__}")
    if cfg not in _TRAINERS:
        _TRAINERS[cfg] = Trainer(cfg)
    return _TRAINERS[cfg]
