"""Shared pieces of the learners: epsilon schedules, legal-action masking, Polyak/hard target
updates, frame stacks, and the Huber loss."""

from __future__ import annotations

import jax
import jax.numpy as jnp

SCHEDULES = ("linear", "step", "constant", "none")
STATUS_NAMES = ("IN_GAME", "GOAL", "CAPTURED_BY_DEFENSE", "OUT_OF_BOUNDS", "OUT_OF_TIME")
NUM_STATUS = len(STATUS_NAMES)
GOAL = 1


def epsilon_schedule(kind: str, start, end, steps, t):
    """Exploration rate at total env step ``t``.

    ``linear``: ``start -> end`` linearly over ``steps`` env steps, then ``end``; ``step`` (seed
    004's abrupt schedule): ``start`` before step ``steps``, ``end`` from it on; ``constant``:
    ``start``; ``none``: 0. ``kind`` is static, the numbers may be traced.
    """
    t = jnp.asarray(t, jnp.float32)
    start = jnp.asarray(start, jnp.float32)
    end = jnp.asarray(end, jnp.float32)
    steps = jnp.asarray(steps, jnp.float32)
    if kind == "linear":
        frac = jnp.clip(t / jnp.maximum(steps, 1.0), 0.0, 1.0)
        return start + frac * (end - start)
    if kind == "step":
        return jnp.where(t < steps, start, end)
    if kind == "constant":
        return start + 0.0 * t
    if kind == "none":
        return 0.0 * t
    raise ValueError(f"epsilon schedule {kind!r} unknown; allowed: {SCHEDULES}")


def masked_argmax(q, mask=None):
    """Argmax over the last axis restricted to ``mask`` (all-False rows fall back to plain argmax)."""
    if mask is None:
        return jnp.argmax(q, axis=-1).astype(jnp.int32)
    any_legal = jnp.any(mask, axis=-1, keepdims=True)
    m = jnp.where(any_legal, mask, True)
    return jnp.argmax(jnp.where(m, q, -jnp.inf), axis=-1).astype(jnp.int32)


def masked_max(q, mask=None):
    """Max over the last axis restricted to ``mask`` (an all-False row gives 0, not -inf)."""
    if mask is None:
        return jnp.max(q, axis=-1)
    any_legal = jnp.any(mask, axis=-1)
    return jnp.where(any_legal, jnp.max(jnp.where(mask, q, -jnp.inf), axis=-1), 0.0)


def random_legal(key, mask):
    """A uniformly random legal action per row of ``mask`` (..., n) (uniform if none is legal)."""
    any_legal = jnp.any(mask, axis=-1, keepdims=True)
    m = jnp.where(any_legal, mask, True)
    return jax.random.categorical(key, jnp.where(m, 0.0, -jnp.inf), axis=-1).astype(jnp.int32)


def huber(x, delta):
    """Huber loss with threshold ``delta`` (quadratic inside, linear outside)."""
    a = jnp.abs(x)
    return jnp.where(a <= delta, 0.5 * x * x, delta * (a - 0.5 * delta))


def polyak(target, online, tau):
    """``target <- (1 - tau) target + tau online`` leafwise."""
    return jax.tree_util.tree_map(lambda t, o: (1.0 - tau) * t + tau * o, target, online)


def tree_where(cond, a, b):
    """Leafwise ``where(cond, a, b)`` with a scalar ``cond``."""
    return jax.tree_util.tree_map(lambda x, y: jnp.where(cond, x, y), a, b)


def stack_reset(obs, k: int):
    """A frame stack ``(E, A, k, *obs)`` that starts from the reset observation ``(E, A, *obs)``
    repeated k times."""
    return jnp.repeat(obs[:, :, None], k, axis=2)


def stack_push(stack, obs):
    """Drop the oldest frame of ``stack (E, A, k, ...)`` and append ``obs (E, A, ...)`` as newest."""
    return jnp.concatenate([stack[:, :, 1:], obs[:, :, None]], axis=2)


def bootstrap_discount(hp, batch):
    """The discount of the bootstrap term: ``hp.gamma`` for one-step batches, the per-sample
    ``gamma^m`` of an n-step batch (``batch.discount``)."""
    return hp.gamma if batch.discount is None else batch.discount


def truncation_bootstrap(hp, batch):
    """Per sample, whether a truncated transition bootstraps (float 0/1): HFO's frame limit with
    ``hp.bootstrap_on_truncation``, its untouched-ball rule with ``hp.bootstrap_on_untouched``."""
    return jnp.where(batch.untouched, hp.bootstrap_on_untouched, hp.bootstrap_on_truncation)


def not_end(batch, hp):
    """1 where the target bootstraps: not terminated, and not truncated unless that truncation
    bootstraps (:func:`truncation_bootstrap`)."""
    trunc = batch.truncated.astype(jnp.float32)
    return (1.0 - batch.terminated.astype(jnp.float32)) * (1.0 - (1.0 - truncation_bootstrap(hp, batch)) * trunc)


def info_get(d, name, default):
    """``d[name]`` when the env's info (or stats) dict has it, else ``default``."""
    return d[name] if name in d else default
