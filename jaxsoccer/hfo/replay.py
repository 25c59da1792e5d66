"""The replay format of ``python -m jaxsoccer.hfo_server --record``: one trial per ``.npz`` file,
the game's state pytree with its leaves stacked over cycles, each cycle's HFO status and the
:class:`~jaxsoccer.game.params.EnvConfig` (as JSON) that rebuilds the env. ``python -m
jaxsoccer.viz --replay FILE ... --out trial.gif`` draws them; :func:`load_replay` gives the states
back for analysis."""

from __future__ import annotations

import dataclasses
import json

import jax
import numpy as np

from jaxsoccer import registry
from jaxsoccer.game.params import EnvConfig
from jaxsoccer.util import files


def save_replay(path: str, cfg: EnvConfig, states, statuses) -> None:
    """Write one trial's states (host pytrees of one game) to ``path`` (.npz, atomically): the
    leaves stacked over cycles, the statuses and the EnvConfig (:func:`load_replay` reads it)."""
    leaves = [jax.tree_util.tree_leaves(s) for s in states]
    arrays = {f"leaf_{i:03d}": np.stack([np.asarray(lv[i]) for lv in leaves]) for i in range(len(leaves[0]))}
    arrays["status"] = np.asarray(statuses, np.int32)
    arrays["config"] = np.asarray(json.dumps(dataclasses.asdict(cfg)))
    with files.atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def load_replay(path: str):
    """``(env, [(state, status), ...])`` of a replay written by :func:`save_replay`."""
    try:
        data = np.load(path)
        cfg = EnvConfig(**json.loads(str(data["config"])))
    except (OSError, KeyError, ValueError, TypeError) as e:
        raise ValueError(f"{path}: not a jaxsoccer replay (trial_NNNNN.npz written by hfo_server --record): {e}") from None
    env, params = registry.make(cfg)
    template = jax.eval_shape(env.reset, jax.random.PRNGKey(0), params)[1]
    treedef = jax.tree_util.tree_structure(template)
    n = treedef.num_leaves
    names = sorted(k for k in data.files if k.startswith("leaf_"))
    if len(names) != n:
        raise ValueError(f"{path}: {len(names)} state arrays but this jaxsoccer's state has {n}; the replay is from another version")
    cols = [data[k] for k in names]
    status = data["status"]
    out = [(jax.tree_util.tree_unflatten(treedef, [c[t] for c in cols]), int(status[t])) for t in range(status.shape[0])]
    return env, out
