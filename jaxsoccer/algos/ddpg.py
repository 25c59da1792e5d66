"""DDPG (Lillicrap et al.) in three forms, chosen from the env's action space (or ``algo.form``).

The actor works in a normalised space: every output lies in [-1, 1] and is mapped to the env's
bounds only when acting, so critic inputs are well scaled whatever the units (e.g. HFO's power
[0, 100] and direction [-180, 180] degrees).

* ``continuous`` (a): ``Box (A, k)``; the actor outputs k values, mapped affinely to [low, high].
* ``parameterised`` (b), Hausknecht & Stone: ``Tuple(Discrete(T), Box(P))``; the actor outputs T
  action-type scores and all P parameters; the env gets ``(argmax of the legal scores, params)``;
  the critic sees the whole output vector and the replay stores the whole (noisy) vector. Bounded
  outputs use *inverting gradients*: ``dQ/da`` is scaled by ``(1 - a) / 2`` where it pushes ``a``
  up and by ``(a + 1) / 2`` where it pushes it down, before the actor's backward pass.
* ``discrete`` (c), seed 001's defender: ``Discrete(n)``; the actor outputs n scores, the action
  is their legal argmax, and the replay stores the n-vector (not a one-hot).

Exploration: Gaussian or Ornstein-Uhlenbeck noise on the normalised output (OU state carried in
the runner, reset at episode starts), plus optional epsilon (uniform random output vector). The
noisy output is clipped to [-1, 1] before it is executed and stored.
"""

from __future__ import annotations

from typing import Tuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import struct

from jaxsoccer.algos import common, networks
from jaxsoccer.algos.buffer import Batch
from jaxsoccer.algos.dqn import make_optimizer
from jaxsoccer.game import spaces

FORMS = ("continuous", "parameterised", "discrete")


@struct.dataclass
class DDPGState:
    actor: dict
    critic: dict
    actor_target: dict
    critic_target: dict
    actor_opt: optax.OptState
    critic_opt: optax.OptState
    updates: jax.Array


def invert_gradients(grad, a, low=-1.0, high=1.0):
    """Hausknecht & Stone's inverting gradients for an ascent direction ``grad`` = dQ/da at ``a``:
    scale by ``(high - a) / (high - low)`` where ``grad > 0`` and by ``(a - low) / (high - low)``
    otherwise, so updates slow down and reverse as ``a`` leaves the bounds."""
    width = high - low
    return jnp.where(grad > 0, grad * (high - a) / width, grad * (a - low) / width)


def detect_form(space, requested: str) -> str:
    """The DDPG form for an action space (``requested`` 'auto' or one of :data:`FORMS`)."""
    if isinstance(space, spaces.Tuple):
        found = "parameterised"
        if len(space.spaces) != 2 or not isinstance(space.spaces[0], spaces.Discrete) or not isinstance(space.spaces[1], spaces.Box):
            raise ValueError(f"parameterised DDPG needs Tuple(Discrete, Box), got {space!r}")
    elif isinstance(space, spaces.Box):
        found = "continuous"
    elif isinstance(space, spaces.Discrete):
        found = "discrete"
    else:
        raise ValueError(f"DDPG cannot handle action space {space!r}")
    if requested not in ("auto",) + FORMS:
        raise ValueError(f"algo.form {requested!r} unknown; allowed: ('auto',) + {FORMS}")
    if requested != "auto" and requested != found:
        raise ValueError(f"algo.form is {requested!r} but the env's action space {space!r} needs {found!r}")
    return found


def _finite_box(box, what):
    lo, hi = np.asarray(box.low, np.float32), np.asarray(box.high, np.float32)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(f"DDPG needs finite bounds for {what}; got low={lo}, high={hi}")
    return jnp.asarray(lo), jnp.asarray(hi)


class DDPG:
    """Static learner object (networks, form, bounds); all state lives in :class:`DDPGState`."""

    kind = "ddpg"

    def __init__(self, algo, action_space, obs_shape: Tuple[int, ...], clip: bool, obs_norm=None):
        self.algo = algo
        self.obs_shape = tuple(obs_shape)
        self.k = algo.frame_stack
        self.clip = clip
        self.form = detect_form(action_space, algo.form)
        if self.form == "continuous":
            self.low, self.high = _finite_box(action_space, "the action Box")
            self.num_types, self.out_dim = 0, action_space.shape[-1]
        elif self.form == "parameterised":
            d, box = action_space.spaces
            self.low, self.high = _finite_box(box, "the action parameters")
            self.num_types = d.n
            self.out_dim = d.n + box.shape[-1]
        else:
            self.num_types = action_space.n
            self.out_dim = action_space.n
        ig = algo.inverting_gradients
        self.inverting = (self.form == "parameterised") if ig is None else bool(ig)
        nd = 1 + len(self.obs_shape)
        a, c = algo.actor, algo.critic
        self.actor = networks.Actor(
            out_dim=self.out_dim,
            input_ndim=nd,
            hidden=tuple(a.hidden),
            squash=not self.inverting,
            act=a.activation,
            kinit=a.init,
            torso=a.torso,
            obs_norm=obs_norm,
        )
        self.critic = networks.Critic(input_ndim=nd, hidden=tuple(c.hidden), act=c.activation, kinit=c.init, torso=c.torso, obs_norm=obs_norm)
        self.stored_action = jax.ShapeDtypeStruct((self.out_dim,), jnp.float32)
        self.noise_dim = self.out_dim

    # -- state ----------------------------------------------------------------------------------
    def init(self, key, hp) -> DDPGState:
        ka, kc = jax.random.split(key)
        dummy = jnp.zeros((1, self.k) + self.obs_shape, jnp.float32)
        actor = self.actor.init(ka, dummy)
        critic = self.critic.init(kc, dummy, jnp.zeros((1, self.out_dim), jnp.float32))
        ao = make_optimizer(hp, hp.actor_lr, self.clip).init(actor)
        co = make_optimizer(hp, hp.critic_lr, self.clip).init(critic)
        return DDPGState(actor=actor, critic=critic, actor_target=actor, critic_target=critic, actor_opt=ao, critic_opt=co, updates=jnp.int32(0))

    def policy_params(self, ls: DDPGState):
        return ls.actor

    def q_values(self, critic_params, obs_stack, out):
        return self.critic.apply(critic_params, obs_stack, out)

    # -- acting ---------------------------------------------------------------------------------
    def to_env(self, out, mask):
        """Map normalised outputs ``(E, A, out_dim)`` to the env's action."""
        if self.form == "continuous":
            return self.low + (out + 1.0) * 0.5 * (self.high - self.low)
        if self.form == "discrete":
            return common.masked_argmax(out, mask)
        types = common.masked_argmax(out[..., : self.num_types], mask)
        prm = self.low + (out[..., self.num_types :] + 1.0) * 0.5 * (self.high - self.low)
        return types, prm

    def _mask(self, mask):
        # a mask that does not describe the action types (e.g. a placeholder) is ignored
        return mask if mask.shape[-1] == self.num_types else None

    def greedy(self, params, obs_stack, mask):
        out = jnp.clip(self.actor.apply(params, obs_stack), -1.0, 1.0)
        return self.to_env(out, self._mask(mask))

    def epsilon_greedy(self, params, obs_stack, mask, key, epsilon):
        """With probability ``epsilon`` a uniformly random actor output in [-1, 1], else the actor's."""
        ke, ku = jax.random.split(key)
        out = jnp.clip(self.actor.apply(params, obs_stack), -1.0, 1.0)
        explore = jax.random.uniform(ke, out.shape[:-1] + (1,)) < epsilon
        out = jnp.where(explore, jax.random.uniform(ku, out.shape, jnp.float32, -1.0, 1.0), out)
        return self.to_env(out, self._mask(mask))

    def act(self, ls: DDPGState, hp, obs_stack, mask, key, env_steps, noise):
        """Noisy action: ``(env_action, stored_output, new_noise_state, epsilon)``."""
        kn, ke, ku = jax.random.split(key, 3)
        out = self.actor.apply(ls.actor, obs_stack)
        z = jax.random.normal(kn, out.shape, jnp.float32)
        if self.algo.noise.kind == "ou":
            noise = noise - hp.noise_theta * noise + hp.noise_sigma * z
            noisy = out + noise
        else:
            noisy = out + hp.noise_sigma * z
        eps = common.epsilon_schedule(self.algo.epsilon.schedule, hp.eps_start, hp.eps_end, hp.eps_steps, env_steps)
        explore = jax.random.uniform(ke, out.shape[:-1] + (1,)) < eps
        noisy = jnp.where(explore, jax.random.uniform(ku, out.shape, jnp.float32, -1.0, 1.0), noisy)
        noisy = jnp.clip(noisy, -1.0, 1.0)
        return self.to_env(noisy, self._mask(mask)), noisy, noise, eps

    # -- learning -------------------------------------------------------------------------------
    def update(self, ls: DDPGState, hp, batch: Batch, key=None):
        """Critic step on the TD error, then actor step along (inverted) dQ/da; Polyak or hard targets."""
        a_next = jnp.clip(self.actor.apply(ls.actor_target, batch.next_obs), -1.0, 1.0)
        q_next = self.critic.apply(ls.critic_target, batch.next_obs, a_next)
        y = jax.lax.stop_gradient(batch.reward + common.bootstrap_discount(hp, batch) * common.not_end(batch, hp) * q_next)

        def critic_loss(cp):
            q = self.critic.apply(cp, batch.obs, batch.action)
            err = q - y
            per = common.huber(err, hp.huber_delta) if self.algo.loss == "huber" else 0.5 * err * err
            return jnp.mean(per), q

        (closs, q), cg = jax.value_and_grad(critic_loss, has_aux=True)(ls.critic)
        copt = make_optimizer(hp, hp.critic_lr, self.clip)
        cu, critic_opt = copt.update(cg, ls.critic_opt, ls.critic)
        critic = optax.apply_updates(ls.critic, cu)

        out, actor_vjp = jax.vjp(lambda ap: self.actor.apply(ap, batch.obs), ls.actor)
        dq_da = jax.grad(lambda a: jnp.sum(self.critic.apply(critic, batch.obs, a)))(out)
        if self.inverting:
            dq_da = invert_gradients(dq_da, out)
        b = out.shape[0]
        (ag,) = actor_vjp(-dq_da / b)  # gradient of the loss -mean Q
        aopt = make_optimizer(hp, hp.actor_lr, self.clip)
        au, actor_opt = aopt.update(ag, ls.actor_opt, ls.actor)
        actor = optax.apply_updates(ls.actor, au)

        n = ls.updates + 1
        if self.algo.target_update == "polyak":
            at = common.polyak(ls.actor_target, actor, hp.tau)
            ct = common.polyak(ls.critic_target, critic, hp.tau)
        else:
            hard = n % jnp.maximum(hp.target_update_every, 1) == 0
            at = common.tree_where(hard, actor, ls.actor_target)
            ct = common.tree_where(hard, critic, ls.critic_target)
        new = DDPGState(actor=actor, critic=critic, actor_target=at, critic_target=ct, actor_opt=actor_opt, critic_opt=critic_opt, updates=n)
        actor_q = jnp.mean(self.critic.apply(critic, batch.obs, jnp.clip(out, -1.0, 1.0)))
        return new, {"loss": closs, "q_mean": jnp.mean(q), "actor_q": actor_q}
