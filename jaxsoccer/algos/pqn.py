"""PQN: parallelised Q-learning with LayerNorm and Q(lambda) returns, no replay, no target network.

After Gallici et al., "Simplifying Deep Temporal Difference Learning" (ICLR 2025). Every iteration
of the training loop (:mod:`jaxsoccer.algos.loop`) collects a rollout of ``algo.pqn.rollout_steps``
vectorised env steps with the epsilon-greedy online network, then :meth:`PQN.update` computes the
Q(lambda) returns of the rollout once, with the network as it was when the rollout ended, and
runs ``algo.pqn.epochs`` passes of ``algo.pqn.minibatches`` gradient steps on the squared (or
Huber) error between ``Q(s_t, a_t)`` and those returns. LayerNorm in the torso (on by default for
PQN: ``algo.network.layer_norm``) is what keeps this stable without a target network.

Returns, per stream (env, agent), backwards over the rollout:
``G_t = r_t + gamma * [ (1 - done_t) * (lambda * G_{t+1} + (1 - lambda) * V(s_{t+1})) + b_t * V(s_{t+1}) ]``
with ``V(s) = max over the legal actions of Q(s, .)``, ``s_{t+1}`` the observation after step t
(``info["final_obs"]`` at an episode end, so a truncated episode bootstraps from its own last
state and never from the next trial's first one), ``b_t`` 1 when step t was truncated by a rule
that bootstraps (:func:`jaxsoccer.algos.common.truncation_bootstrap`), and ``G_T = V(s_T)`` after
the last step.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from flax import struct

from jaxsoccer.algos import common, networks
from jaxsoccer.algos.dqn import DQN, make_optimizer


@struct.dataclass
class PQNState:
    params: dict
    opt_state: optax.OptState
    updates: jax.Array  # () int32 gradient updates applied


@struct.dataclass
class Rollout:
    """One rollout, leaves ``(T, E, A, ...)`` (terminal flags broadcast over the agents)."""

    stack: jax.Array  # (T, E, A, k, *obs) frame stacks the actions were chosen from
    action: jax.Array  # (T, E, A) int32
    reward: jax.Array  # (T, E, A) float32 (scaled by algo.reward_scale)
    next_obs: jax.Array  # (T, E, A, *obs) observation after the step (final_obs at an end)
    next_mask: jax.Array  # (T, E, A, n) legal actions there
    terminated: jax.Array  # (T, E, A) bool
    truncated: jax.Array  # (T, E, A) bool
    untouched: jax.Array  # (T, E, A) bool the truncation is the untouched-ball rule


def lambda_returns(reward, v_next, done, boot, gamma, lam):
    """Q(lambda) returns over the leading (time) axis; see the module docstring. ``done`` and
    ``boot`` (float 0/1) are per step: the episode ended / its end bootstraps from ``v_next``."""
    cont = 1.0 - done

    def back(g_next, x):
        r, v, c, b = x
        g = r + gamma * (c * (lam * g_next + (1.0 - lam) * v) + b * v)
        return g, g

    _, g = jax.lax.scan(back, v_next[-1], (reward, v_next, cont, boot), reverse=True)
    return g


class PQN(DQN):
    """Static learner object; shares the DQN family's network, acting (``DQN.act``: epsilon-greedy
    with the online parameters, as ``act_with_average`` is refused for PQN) and learning-rate
    schedule."""

    kind = "pqn"

    def __init__(self, algo, num_actions, obs_shape, clip: bool):
        super().__init__(algo, num_actions, obs_shape, clip)
        self.net = networks.q_network_from_config(algo.network, self.num_actions, 1 + len(self.obs_shape), False, layer_norm=True)
        self.updates_per_iteration = algo.pqn.epochs * algo.pqn.minibatches

    def init(self, key, hp) -> PQNState:
        dummy = jnp.zeros((1, self.k) + self.obs_shape, jnp.float32)
        params = self.net.init(key, dummy)
        return PQNState(params=params, opt_state=make_optimizer(hp, hp.lr, self.clip).init(params), updates=jnp.int32(0))

    def policy_params(self, ls: PQNState):
        return ls.params

    def targets(self, params, hp, ro: Rollout):
        """``(T, E, A)`` Q(lambda) returns of a rollout (no gradient)."""
        next_stack = jax.vmap(common.stack_push)(ro.stack, ro.next_obs)
        v_next = common.masked_max(self.net.apply(params, next_stack), ro.next_mask)
        trunc = ro.truncated.astype(jnp.float32)
        done = jnp.maximum(ro.terminated.astype(jnp.float32), trunc)
        boot = trunc * jnp.where(ro.untouched, hp.bootstrap_on_untouched, hp.bootstrap_on_truncation)
        return jax.lax.stop_gradient(lambda_returns(ro.reward, v_next, done, boot, hp.gamma, hp.pqn_lambda))

    def update(self, ls: PQNState, hp, ro: Rollout, key):
        """Targets once, then ``epochs`` x ``minibatches`` gradient steps; returns ``(state, info)``
        with ``loss`` and ``q_mean`` summed over the steps (the loop divides by ``updates``)."""
        p = self.algo.pqn
        g = self.targets(ls.params, hp, ro)
        n = g.size
        flat = lambda x: x.reshape((n,) + x.shape[3:])
        data = (flat(ro.stack), flat(ro.action).astype(jnp.int32), flat(g))
        mb = n // p.minibatches

        def loss_fn(params, obs, action, target):
            q = self.net.apply(params, obs)
            q_sa = jnp.take_along_axis(q, action[:, None], axis=-1)[:, 0]
            err = q_sa - target
            per = common.huber(err, hp.huber_delta) if self.algo.loss == "huber" else 0.5 * err * err
            return jnp.mean(per), q_sa

        def step(carry, batch):
            st, loss_sum, q_sum = carry
            (loss, q_sa), grads = jax.value_and_grad(loss_fn, has_aux=True)(st.params, *batch)
            opt = make_optimizer(hp, self.learning_rate(hp, st.updates), self.clip)
            upd, opt_state = opt.update(grads, st.opt_state, st.params)
            st = PQNState(params=optax.apply_updates(st.params, upd), opt_state=opt_state, updates=st.updates + 1)
            return (st, loss_sum + loss, q_sum + jnp.mean(q_sa)), None

        def epoch(carry, k):
            perm = jax.random.permutation(k, n)
            batches = jax.tree_util.tree_map(lambda x: x[perm].reshape((p.minibatches, mb) + x.shape[1:]), data)
            return jax.lax.scan(step, carry, batches)[0], None

        zero = jnp.float32(0)
        (st, loss_sum, q_sum), _ = jax.lax.scan(epoch, (ls, zero, zero), jax.random.split(key, p.epochs))
        return st, {"loss": loss_sum, "q_mean": q_sum}
