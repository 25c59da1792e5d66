"""The DQN family in one learner: DQN (Mnih et al.), Double DQN, dueling head, by flags.

* Double DQN: the target network evaluates the online network's (legal) argmax at the next state.
* Dueling: ``Q = V + A - mean(A)`` (see :func:`networks.dueling_aggregate`); with ``double`` this is
  "Dueling DDQN".
* Legal-action masking in the greedy choice, in the random exploration and in the bootstrap max
  (the final transition's mask is ``info["final_action_mask"]``, stored in the replay).
* Target network: hard copy every ``target_update_every`` gradient updates, or Polyak with ``tau``.
* Loss Huber (``huber_delta``) or MSE; optional global-norm clipping; Adam via optax.
* n-step returns (``algo.n_step``, built by the replay: ``batch.discount``) and Bellemare et al.'s
  (2016) advantage learning (``algo.advantage_learning`` = alpha): the target loses
  ``alpha * (max_b Q_target(s, b) - Q_target(s, a))`` over the legal ``b``, which keeps the greedy
  action and widens the gaps to the others by about ``1 / (1 - alpha)``.
* ``algo.policy_average`` (rate per update): the policy that is saved and evaluated is an
  exponential moving average of the online parameters (Polyak averaging of iterates), while
  acting during training keeps the online ones. A greedy snapshot of the online network can sit
  on no-op actions whose Q gap is below its update-to-update jitter; the average smooths that out.
  With ``algo.act_with_average`` the average also acts during training, so the replay holds the
  states the saved policy visits (its own deadlocks included) rather than the online one's.
* ``bootstrap_on_truncation`` / ``bootstrap_on_untouched`` (traced 0/1): whether an OUT_OF_TIME by
  HFO's frame limit (default 1: a time limit) / by its untouched-ball rule (default 0: a failure
  of play, terminal like OUT_OF_BOUNDS) bootstraps. The papers treat every trial end as terminal
  (both 0).
"""

from __future__ import annotations

from typing import Optional, Tuple

import jax
import jax.numpy as jnp
import optax
from flax import struct

from jaxsoccer.algos import common, networks
from jaxsoccer.algos.buffer import Batch


@struct.dataclass
class DQNState:
    params: dict
    target_params: dict
    opt_state: optax.OptState
    updates: jax.Array  # () int32 gradient updates applied
    avg_params: Optional[dict] = None  # moving average of params (algo.policy_average > 0), else None


def make_optimizer(hp, lr, clip: bool) -> optax.GradientTransformation:
    """Adam with a traced learning rate (and optional traced global-norm clipping)."""
    parts = [optax.clip_by_global_norm(hp.max_grad_norm)] if clip else []
    parts += [optax.scale_by_adam(eps=hp.adam_eps), optax.scale(-lr)]
    return optax.chain(*parts)


def td_targets(q_next_target, q_next_online, reward, terminated, truncated, next_mask, gamma, bootstrap_on_truncation, double: bool):
    """TD targets ``r + gamma * not_end * Q_target(s', a*)`` (one-step, or n-step with ``r`` the
    discounted sum and ``gamma`` the per-sample ``gamma^m``).

    ``a*`` = legal argmax of the online net (double) or of the target net (vanilla). ``not_end``
    is 0 on ``terminated`` and, unless ``bootstrap_on_truncation`` (a scalar or per sample), on
    ``truncated``.
    """
    if double:
        a_star = common.masked_argmax(q_next_online, next_mask)
        boot = jnp.take_along_axis(q_next_target, a_star[..., None], axis=-1)[..., 0]
        boot = jnp.where(jnp.any(next_mask, axis=-1), boot, 0.0)
    else:
        boot = common.masked_max(q_next_target, next_mask)
    not_end = (1.0 - terminated.astype(jnp.float32)) * (1.0 - (1.0 - bootstrap_on_truncation) * truncated.astype(jnp.float32))
    return reward + gamma * not_end * boot


class DQN:
    """Static learner object (network, flags); all state lives in :class:`DQNState`."""

    kind = "dqn"

    def __init__(self, algo, num_actions: int, obs_shape: Tuple[int, ...], clip: bool):
        self.algo = algo
        self.num_actions = int(num_actions)
        self.obs_shape = tuple(obs_shape)
        self.k = algo.frame_stack
        self.clip = clip
        self.net = networks.q_network_from_config(algo.network, self.num_actions, 1 + len(self.obs_shape), algo.dueling)
        self.stored_action = jax.ShapeDtypeStruct((), jnp.int32)
        self.noise_dim = 1  # no exploration-noise state

    # -- state ----------------------------------------------------------------------------------
    def init(self, key, hp) -> DQNState:
        dummy = jnp.zeros((1, self.k) + self.obs_shape, jnp.float32)
        params = self.net.init(key, dummy)
        opt = make_optimizer(hp, hp.lr, self.clip)
        return DQNState(
            params=params, target_params=params, opt_state=opt.init(params), updates=jnp.int32(0), avg_params=params if self.algo.policy_average > 0 else None
        )

    def policy_params(self, ls: DQNState):
        """The parameters of the saved / evaluated policy: the moving average when
        ``algo.policy_average`` > 0, else the online ones."""
        return ls.params if ls.avg_params is None else ls.avg_params

    def q_values(self, params, obs_stack):
        return self.net.apply(params, obs_stack)

    # -- acting ---------------------------------------------------------------------------------
    def greedy(self, params, obs_stack, mask):
        """Greedy legal action ``(E, A)`` for stacks ``(E, A, k, *obs)``."""
        return common.masked_argmax(self.net.apply(params, obs_stack), mask)

    def epsilon_greedy(self, params, obs_stack, mask, key, epsilon):
        """A uniformly random legal action with probability ``epsilon``, else the greedy one."""
        greedy = self.greedy(params, obs_stack, mask)
        # one draw per step: n uniforms pick a uniformly random legal action (argmax of iid
        # uniforms over the legal set), one more decides whether to explore
        u = jax.random.uniform(key, greedy.shape + (self.num_actions + 1,))
        return jnp.where(u[..., -1] < epsilon, common.masked_argmax(u[..., :-1], mask), greedy).astype(jnp.int32)

    def act(self, ls: DQNState, hp, obs_stack, mask, key, env_steps, noise):
        """Epsilon-greedy over legal actions: ``(env_action, stored_action, noise, epsilon)``."""
        eps = common.epsilon_schedule(self.algo.epsilon.schedule, hp.eps_start, hp.eps_end, hp.eps_steps, env_steps)
        params = ls.avg_params if self.algo.act_with_average else ls.params
        a = self.epsilon_greedy(params, obs_stack, mask, key, eps)
        return a, a, noise, eps

    # -- learning -------------------------------------------------------------------------------
    lr_decay_updates = 1  # set by the training loop: the run's gradient updates (for algo.lr_end)

    def learning_rate(self, hp, updates):
        """``hp.lr``, or with ``algo.lr_end`` the linear decay to it over ``lr_decay_updates``."""
        if self.algo.lr_end is None:
            return hp.lr
        frac = jnp.clip(updates.astype(jnp.float32) / float(max(1, self.lr_decay_updates)), 0.0, 1.0)
        return hp.lr + (self.algo.lr_end - hp.lr) * frac

    def update(self, ls: DQNState, hp, batch: Batch, key=None):
        """One gradient step on ``batch``; returns ``(new_state, {"loss", "q_mean"})``."""
        q_next_t = self.net.apply(ls.target_params, batch.next_obs)
        q_next_o = self.net.apply(ls.params, batch.next_obs) if self.algo.double else None
        y = td_targets(
            q_next_t,
            q_next_o,
            batch.reward,
            batch.terminated,
            batch.truncated,
            batch.next_mask,
            common.bootstrap_discount(hp, batch),
            common.truncation_bootstrap(hp, batch),
            self.algo.double,
        )
        alpha = self.algo.advantage_learning
        if alpha > 0:
            q_t = self.net.apply(ls.target_params, batch.obs)
            q_t_sa = jnp.take_along_axis(q_t, batch.action[:, None].astype(jnp.int32), axis=-1)[:, 0]
            y = y - alpha * (common.masked_max(q_t, batch.mask) - q_t_sa)
        y = jax.lax.stop_gradient(y)

        def loss_fn(params):
            q = self.net.apply(params, batch.obs)
            q_sa = jnp.take_along_axis(q, batch.action[:, None].astype(jnp.int32), axis=-1)[:, 0]
            err = q_sa - y
            per = common.huber(err, hp.huber_delta) if self.algo.loss == "huber" else 0.5 * err * err
            return jnp.mean(per), q_sa

        (loss, q_sa), grads = jax.value_and_grad(loss_fn, has_aux=True)(ls.params)
        opt = make_optimizer(hp, self.learning_rate(hp, ls.updates), self.clip)
        upd, opt_state = opt.update(grads, ls.opt_state, ls.params)
        params = optax.apply_updates(ls.params, upd)
        n = ls.updates + 1
        if self.algo.target_update == "polyak":
            target = common.polyak(ls.target_params, params, hp.tau)
        else:
            target = common.tree_where(n % jnp.maximum(hp.target_update_every, 1) == 0, params, ls.target_params)
        avg = None if ls.avg_params is None else common.polyak(ls.avg_params, params, self.algo.policy_average)
        new = DQNState(params=params, target_params=target, opt_state=opt_state, updates=n, avg_params=avg)
        return new, {"loss": loss, "q_mean": jnp.mean(q_sa)}
