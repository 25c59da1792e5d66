"""A trained policy back from its run folder, as a jittable function.

    pol = jaxsoccer.load_policy("runs/dqn_1v0")         # the folder python -m jaxsoccer.train wrote
    obs, state = pol.env.reset(key, pol.params)
    action = jax.jit(pol.act)(obs, key)                  # greedy; (A,) ids / parameters
    eps = jaxsoccer.rollout(pol.env, pol.params, pol, key, num_envs=256, num_steps=2000)

``act(obs, key, mask=None)`` takes one game's observation ``(A, dim)`` (and its legal-action mask
``(A, n)``, ``env.action_mask(state, params)``; all legal when None) and returns the greedy
action. A run trained on stacked frames (``algo.frame_stack`` > 1) needs the stack: ``act`` then
raises and the carry protocol does it (``init_carry(obs)``, ``step(key, obs, state, carry) ->
(action, carry)``, what :func:`jaxsoccer.rollout` and ``jaxsoccer.viz`` use). The network
parameters are those saved in ``policy.msgpack`` (the final or the averaged ones, as
``policy.json`` says), of sweep grid point ``point`` and training seed ``seed``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer.algos import common
from jaxsoccer.env import SoccerEnv
from jaxsoccer.evaluate import load_run


class LoadedPolicy:
    """The greedy policy of one (grid point, seed) of a training run; see the module docstring."""

    def __init__(self, trainer, net_params, meta):
        self.trainer, self.net_params, self.meta = trainer, net_params, meta
        self.env, self.params = trainer.env, trainer.env_params
        self.frame_stack = int(trainer.k)
        self.config = trainer.cfg

    def _greedy(self, stack, mask):
        a = self.trainer.learner.greedy(self.net_params, stack, mask)
        return jax.tree.map(lambda x: x[0], a)

    def act(self, obs, key=None, mask=None):
        """The greedy action for one game's observation ``obs`` (A, dim); ``key`` is accepted for
        the common ``act(obs, key)`` signature (the greedy policy draws nothing)."""
        if self.frame_stack != 1:
            raise ValueError(
                f"this run stacks {self.frame_stack} frames (algo.frame_stack): use init_carry(obs) / step(key, obs, state, carry), "
                f"or pass the policy object to jaxsoccer.rollout"
            )
        return self._greedy(self.init_carry(obs), self._legal(mask))

    def _legal(self, mask):
        """The learner's (1, A, n) mask: ``mask`` (A, n) where the run learned with masks, else all legal."""
        if mask is None or not self.trainer.has_mask:
            return jnp.ones((1, self.trainer.num_agents, 1), bool)
        return jnp.asarray(mask, bool)[None]

    def init_carry(self, obs):
        """The frame stack of a trial's first observation."""
        return common.stack_reset(jnp.asarray(obs)[None].astype(self.trainer.obs_dtype), self.frame_stack)

    def step(self, key, obs, state, carry):
        """The greedy action in ``state``, whose observation ``obs`` the stack ``carry`` already
        holds (``init_carry`` at a trial's start, ``push`` after every step)."""
        mask = self.env.action_mask(state, self.params) if self.trainer.has_mask else None
        return self._greedy(carry, self._legal(mask))

    def push(self, carry, obs):
        """The stack after the next observation."""
        return common.stack_push(carry, jnp.asarray(obs)[None].astype(self.trainer.obs_dtype))


def load_policy(run_dir: str, point: int = 0, seed: int = 0) -> LoadedPolicy:
    """The greedy policy saved in a ``python -m jaxsoccer.train`` run folder (see the module
    docstring); ``point`` / ``seed``: which sweep grid point and training seed."""
    trainer, policy, meta = load_run(run_dir)
    n_points, n_seeds = jax.tree_util.tree_leaves(policy)[0].shape[:2]
    if not 0 <= point < n_points:
        raise ValueError(f"point {point} out of range: the run {run_dir} has {n_points} grid point(s)")
    if not 0 <= seed < n_seeds:
        raise ValueError(f"seed {seed} out of range: the run {run_dir} has {n_seeds} seed(s)")
    if not isinstance(trainer.env, SoccerEnv):
        raise ValueError(
            f"{run_dir} was trained on {trainer.cfg.env.scenario!r}, which is not a soccer game (a probe MDP: no pitch, no HFO "
            f"actions); use a run of a soccer scenario, e.g. python -m jaxsoccer.train --config configs/smoke.yaml --out DIR"
        )
    return LoadedPolicy(trainer, jax.tree.map(lambda x: jnp.asarray(x[point, seed]), policy), meta)
