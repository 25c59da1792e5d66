"""Traced numeric hyperparameters (a pytree), built from a config, stackable over a sweep grid.

Static settings (sizes, loop lengths, flags that change the graph) stay in the frozen config;
the numbers here are traced, so seeds x grid points run as one vmapped call.
"""

from __future__ import annotations

import json
from typing import Dict, List

import jax
import jax.numpy as jnp
from flax import struct

from jaxsoccer.algos import config as C


@struct.dataclass
class HParams:
    gamma: jax.Array
    lr: jax.Array
    max_grad_norm: jax.Array  # only used when clipping is on (config value not null)
    huber_delta: jax.Array
    target_update_every: jax.Array  # int32, in gradient updates
    tau: jax.Array
    bootstrap_on_truncation: jax.Array  # float32 0/1 (HFO's frame limit)
    bootstrap_on_untouched: jax.Array  # float32 0/1 (HFO's untouched-ball rule)
    adam_eps: jax.Array
    eps_start: jax.Array
    eps_end: jax.Array
    eps_steps: jax.Array
    success_prob: jax.Array
    actor_lr: jax.Array
    critic_lr: jax.Array
    noise_sigma: jax.Array
    noise_theta: jax.Array
    pqn_lambda: jax.Array


# dotted config key -> HParams field
FIELD_OF = {
    "algo.gamma": "gamma",
    "algo.lr": "lr",
    "algo.max_grad_norm": "max_grad_norm",
    "algo.huber_delta": "huber_delta",
    "algo.target_update_every": "target_update_every",
    "algo.tau": "tau",
    "algo.bootstrap_on_truncation": "bootstrap_on_truncation",
    "algo.bootstrap_on_untouched": "bootstrap_on_untouched",
    "algo.adam_eps": "adam_eps",
    "algo.epsilon.start": "eps_start",
    "algo.epsilon.end": "eps_end",
    "algo.epsilon.steps": "eps_steps",
    "algo.success_replay.prob": "success_prob",
    "algo.actor_lr": "actor_lr",
    "algo.critic_lr": "critic_lr",
    "algo.noise.sigma": "noise_sigma",
    "algo.noise.theta": "noise_theta",
    "algo.pqn.lam": "pqn_lambda",
}
assert set(FIELD_OF) == set(C.SWEEPABLE)


def _value(cfg: C.Config, key: str):
    v = C.get_path(cfg, key)
    if key == "algo.max_grad_norm" and v is None:
        return 0.0
    return float(v)


def from_config(cfg: C.Config, point: Dict = None) -> HParams:
    """Hyperparameters of ``cfg``, with the values of one sweep ``point`` ({dotted key: value})."""
    point = point or {}
    vals = {}
    for key, name in FIELD_OF.items():
        v = point.get(key, _value(cfg, key))
        if v is None:
            raise ValueError(f"train.sweep: {key} value None is not allowed in a sweep")
        dt = jnp.int32 if name == "target_update_every" else jnp.float32
        vals[name] = jnp.asarray(float(v), dt) if dt == jnp.float32 else jnp.asarray(int(v), dt)
    return HParams(**vals)


def grid(cfg: C.Config):
    """``(points, stacked HParams with leading axis len(points))`` for the config's sweep grid."""
    points: List[Dict] = C.sweep_points(cfg)
    hps = [from_config(cfg, p) for p in points]
    return points, jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *hps)


def clipping_enabled(cfg: C.Config) -> bool:
    """Static: gradient clipping is compiled in when configured or swept."""
    return cfg.algo.max_grad_norm is not None or any(k == "algo.max_grad_norm" for k, _ in cfg.train.sweep)


def static_key(cfg: C.Config) -> str:
    """A string that identifies everything the compiled functions depend on statically: the config
    with the traced (sweepable) values neutralised and the bookkeeping fields dropped."""
    raw = C.to_dict(cfg)
    for k in C.SWEEPABLE:
        node = raw
        parts = k.split(".")
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = None
    raw["algo"]["max_grad_norm"] = clipping_enabled(cfg)
    for k in ("seed", "seeds", "total_env_steps", "eval_episodes", "eval_max_steps", "checkpoint_every"):
        raw["train"].pop(k)
    raw["train"]["sweep"] = sorted(k for k, _ in cfg.train.sweep)
    # defense only changes the graph through the success-replay criterion
    raw["env"]["defense"] = cfg.env.is_defense if cfg.algo.success_replay.enabled else None
    return json.dumps(raw, sort_keys=True, default=repr)
