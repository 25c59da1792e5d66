"""Demonstrations in the replay, DDPGfD-style (seed 003; ``algo.demonstrations``): before the first
update, ``env_steps`` transitions of one of HFO's own behaviours (``game.demonstrations``: HFO's
GO_TO_BALL, or the agent2d shot of HFO's SHOOT) are played by the learner's envs and stored, each
action as the parameterised DDPG output that executes it: the chosen type's score +1, the others
-1, every parameter mapped from the env's bounds to [-1, 1] (the unused ones at their bounds'
centre). As in DDPGfD the demonstrations are kept for the whole run, in a store of their own that
is never overwritten, and every sampled transition comes from it with probability ``prob`` (a
fixed share where DDPGfD uses priorities). The burn-in steps go through the loop's own storing
path (n-step returns and frame stacks as for the learner's steps), are not counted in
``env_steps`` (the training budget) and leave the envs where they stopped; their episodes are not
in the training metrics.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxsoccer.algos import buffer as B
from jaxsoccer.game import demonstrations as demo


def check(trainer) -> None:
    """A clear error where the burn-in cannot run (ValueError naming what is needed)."""
    dm = trainer.cfg.algo.demonstrations
    if dm.behaviour == "none":
        return
    env_actions = getattr(trainer.env.cfg, "actions", None)
    if env_actions != "low_level" or getattr(trainer.learner, "form", None) != "parameterised":
        raise ValueError(
            f"algo.demonstrations.behaviour {dm.behaviour!r} needs HFO's low-level actions with the parameterised DDPG form; "
            f"scenario {trainer.cfg.env.scenario!r} has actions {env_actions!r} and the DDPG form is {getattr(trainer.learner, 'form', None)!r}"
        )


def stored_output(learner, atype, p):
    """The normalised DDPG output (A, T + 6) that executes low-level actions ``(atype, p)``."""
    T = learner.num_types
    scores = jnp.where(jax.nn.one_hot(atype, T) > 0, 1.0, -1.0)
    prm = jnp.clip(2.0 * (p - learner.low) / (learner.high - learner.low) - 1.0, -1.0, 1.0)
    return jnp.concatenate([scores, prm], -1).astype(jnp.float32)


def burn_in(trainer, runner, env_params):
    """``runner`` after ``algo.demonstrations.env_steps`` demonstration steps (see the module docstring)."""
    dm = trainer.cfg.algo.demonstrations
    if dm.behaviour == "none":
        return runner
    env = trainer.env
    E = trainer.E
    iters = -(-dm.env_steps // E)

    def one(r, _):
        key, k_demo, k_env = jax.random.split(r.key, 3)
        atype, p = jax.vmap(lambda st, k: demo.behaviour_low_level(env.cfg, env.layout, st, env_params, dm.behaviour, k))(
            r.env_state, jax.random.split(k_demo, E)
        )
        out = jax.vmap(lambda a, q: stored_output(trainer.learner, a, q))(atype, p)
        act = ((atype, p), out, r.noise, jnp.float32(0.0))
        out_step = trainer._vstep(jax.random.split(k_env, E), r.env_state, act[0], env_params)
        r, _, _ = trainer._after_step(r.replace(key=key), act, out_step, trainer._zero_acc())
        return r, None

    main = runner.buffer
    store = B.init(trainer._example_row((trainer.streams,)), iters)
    runner, _ = jax.lax.scan(one, runner.replace(buffer=store), None, length=iters)
    return runner.replace(buffer=main, demos=runner.buffer, env_steps=jnp.int32(0))


def mix(trainer, runner, key, batch, gamma):
    """``batch`` with each transition replaced by a demonstration with probability ``prob``."""
    if runner.demos is None:
        return batch
    a = trainer.cfg.algo
    k_sample, k_mix = jax.random.split(jax.random.fold_in(key, 1))
    demo_batch = B.sample(runner.demos, k_sample, a.batch_size, trainer.k, a.n_step, gamma)
    return B.mix(k_mix, batch, demo_batch, a.demonstrations.prob, True)
