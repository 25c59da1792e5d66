"""Analytic policy gradient (APG): learn a policy by differentiating the simulator.

No critic and no replay: every iteration of the training loop (:mod:`jaxsoccer.algos.loop`) rolls
all ``num_envs`` envs on for ``algo.apg.horizon`` steps with the current policy, from where the
previous iteration left them (a truncated horizon: trials run on across iterations, and a trial
that ends inside the segment is followed by the next one, whose first state does not depend on
the policy), and takes the gradient of the discounted reward of the segment,

    J(theta) = mean over envs and agents of  sum_{t < H} gamma^t r_t ,

with respect to the policy parameters *through the env steps*: the actions' effect on the
physics (dash, turn, kick ...), the observations the policy reads next, and the reward terms.
One optax step (Adam at ``algo.actor_lr``, global-norm clipping at ``algo.max_grad_norm``)
follows per segment. The env must be built with ``differentiable: true`` (fixed-count collision
loops, dense branches) and a continuous action space (``actions: dash``, ``kick`` or ``move_kick``).

Where the true return has no gradient, the learner needs a smooth surrogate, chosen in the
config and evaluated on the true task:

* the reward: a success indicator (the kickable gate, a goal) has no gradient; the
  ``approach_ball`` and ``ball_to_goal`` reward sets (:mod:`jaxsoccer.game.rewards`) add the
  metres the player gained toward the ball / the ball toward the goal each cycle, so the
  segment's return is the distance closed;
* quantised commands: HFO quantises a dash direction to 45-degree steps, where the true
  derivative is 0; ``algo.apg.straight_through`` (default on) sets the env's
  ``PhysicsParams.dash_direction_straight_through`` to 1, a straight-through derivative. The
  simulated values never depend on it, so training and evaluation run the same game. HFO's
  0.001 rounding of commands is always straight through (``game.actions``).

Output head ``algo.apg.head``: ``direct`` (each output in [-1, 1] mapped to its action bound) or
``polar`` for a (power, direction) action such as HFO's continuous DASH: the first two outputs are
a vector in the unit disc, executed as power = its length and direction = its angle (the rest
direct). The direct head has a saddle at power 0 where neither output gets a gradient (a dash of
no power has no direction); the polar one moves smoothly through it.

Exploration: Gaussian noise of ``algo.noise.sigma`` on the [-1, 1] output during the training
rollout (reparameterised: the gradient passes through it); the saved policy is the noise-free one.
"""

from __future__ import annotations

from typing import Tuple

import jax
import jax.numpy as jnp
import optax
from flax import struct

from jaxsoccer.algos import networks
from jaxsoccer.algos.ddpg import _finite_box
from jaxsoccer.algos.dqn import make_optimizer
from jaxsoccer.game import spaces


@struct.dataclass
class APGState:
    params: dict
    opt_state: optax.OptState
    updates: jax.Array  # () int32 gradient steps applied


class APG:
    """Static learner object (actor network, action bounds); the state lives in :class:`APGState`."""

    kind = "apg"
    updates_per_iteration = 1

    def __init__(self, algo, action_space, obs_shape: Tuple[int, ...], clip: bool, obs_norm=None):
        if not isinstance(action_space, spaces.Box):
            raise ValueError(
                f"algo.name 'apg' needs a continuous (Box) action space to differentiate through; got {action_space!r} "
                "(use env.overrides.actions: dash, kick or move_kick)"
            )
        self.algo = algo
        self.obs_shape = tuple(obs_shape)
        self.k = algo.frame_stack
        self.clip = clip
        self.low, self.high = _finite_box(action_space, "the action Box")
        self.out_dim = action_space.shape[-1]
        if algo.apg.head == "polar" and self.out_dim < 2:
            raise ValueError(f"algo.apg.head 'polar' needs an action of at least 2 values (power, direction); got {action_space!r}")
        a = algo.actor
        self.actor = networks.Actor(
            out_dim=self.out_dim,
            input_ndim=1 + len(self.obs_shape),
            hidden=tuple(a.hidden),
            squash=True,
            act=a.activation,
            kinit=a.init,
            torso=a.torso,
            obs_norm=obs_norm,
        )
        self.stored_action = jax.ShapeDtypeStruct((self.out_dim,), jnp.float32)
        self.noise_dim = 1  # no noise state is carried

    def init(self, key, hp) -> APGState:
        params = self.actor.init(key, jnp.zeros((1, self.k) + self.obs_shape, jnp.float32))
        return APGState(params=params, opt_state=make_optimizer(hp, hp.actor_lr, self.clip).init(params), updates=jnp.int32(0))

    def policy_params(self, ls: APGState):
        return ls.params

    def to_env(self, out):
        """The env action of outputs ``out`` (..., out_dim) in [-1, 1] (the polar head's first two
        are a vector: its length, capped at 1, is the power, its angle the direction)."""
        lin = lambda o, lo, hi: lo + (o + 1.0) * 0.5 * (hi - lo)
        if self.algo.apg.head == "direct":
            return lin(out, self.low, self.high)
        v = out[..., :2]
        power = jnp.minimum(jnp.sqrt(jnp.sum(v * v, -1, keepdims=True) + 1e-12), 1.0)
        direction = jnp.arctan2(v[..., 1:2], v[..., 0:1]) / jnp.pi
        lo, hi = self.low, self.high
        return jnp.concatenate([power * hi[..., :1], lin(direction, lo[..., 1:2], hi[..., 1:2]), lin(out[..., 2:], lo[..., 2:], hi[..., 2:])], -1)

    def greedy(self, params, obs_stack, mask=None):
        return self.to_env(self.actor.apply(params, obs_stack))

    def epsilon_greedy(self, params, obs_stack, mask, key, epsilon):
        """With probability ``epsilon`` a uniform random output in [-1, 1], else the policy's."""
        ke, ku = jax.random.split(key)
        out = self.actor.apply(params, obs_stack)
        explore = jax.random.uniform(ke, out.shape[:-1] + (1,)) < epsilon
        return self.to_env(jnp.where(explore, jax.random.uniform(ku, out.shape, jnp.float32, -1.0, 1.0), out))

    def act(self, ls: APGState, hp, obs_stack, mask, key, env_steps, noise):
        """The training rollout's action, differentiable in ``ls.params``: ``(env_action, output,
        noise state, epsilon 0)``."""
        out = self.actor.apply(ls.params, obs_stack)
        out = jnp.clip(out + hp.noise_sigma * jax.random.normal(key, out.shape, jnp.float32), -1.0, 1.0)
        return self.to_env(out), out, noise, jnp.float32(0)

    def segment_return(self, rewards, gamma):
        """``J``: the discounted sum over the leading (step) axis of ``rewards (H, E, A)``, mean over the rest."""
        disc = gamma ** jnp.arange(rewards.shape[0], dtype=jnp.float32)
        return jnp.mean(jnp.tensordot(disc, rewards, axes=1))

    def apply_gradient(self, ls: APGState, hp, grads):
        """One optax step along the ascent direction ``grads`` of ``J``."""
        opt = make_optimizer(hp, hp.actor_lr, self.clip)
        neg = jax.tree_util.tree_map(lambda g: -g, grads)
        upd, opt_state = opt.update(neg, ls.opt_state, ls.params)
        return APGState(params=optax.apply_updates(ls.params, upd), opt_state=opt_state, updates=ls.updates + 1)


def prepare_env(cfg, env, env_params):
    """The env params APG trains and evaluates with; refuses an env that is not built to be
    differentiated. With ``algo.apg.straight_through`` the dash-direction surrogate is on (the
    simulated values are the same)."""
    if not getattr(getattr(env, "cfg", None), "differentiable", False):
        raise ValueError(
            f"algo.name 'apg' differentiates through the env; scenario {cfg.env.scenario!r} is built with differentiable = false "
            "(set env.overrides.differentiable: true)"
        )
    if not cfg.algo.apg.straight_through:
        return env_params
    return env_params.replace(physics=env_params.physics.replace(dash_direction_straight_through=1.0))


def segment_update(trainer, hp, env_params, runner, acc, step_keys):
    """One APG iteration of a training-loop run (:class:`jaxsoccer.algos.loop.Trainer`): roll its
    envs ``len(step_keys)`` steps as a function of the policy parameters, differentiate the
    segment's discounted return, apply the step. Returns ``(runner, acc)``; ``loss`` logs -J and
    ``q_mean`` logs J (per env and agent, in learner units)."""

    def segment(params):
        def one_step(c, k):
            r, a, row = trainer._env_step(c[0], k, hp, env_params, c[1])
            return (r, a), row.reward

        start = runner.replace(learner=runner.learner.replace(params=params))
        (end, acc2), rewards = jax.lax.scan(one_step, (start, acc), step_keys)
        return trainer.learner.segment_return(rewards, hp.gamma), (end, acc2)

    (ret, (end, acc)), grads = jax.value_and_grad(segment, has_aux=True)(runner.learner.params)
    ls = trainer.learner.apply_gradient(runner.learner, hp, grads)
    acc = dict(acc, updates=acc["updates"] + 1, loss=acc["loss"] - ret, q_mean=acc["q_mean"] + ret)
    return end.replace(learner=ls), acc
