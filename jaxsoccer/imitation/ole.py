"""Seed 000's offline learning environment (OLE): imitation with delayed reward over recorded demonstrations.

The scripted defence's recorded decisions (block 1: POSITION, INTERCEPT, DASH, TURN or HANDOVER to
block 2: PRESS or OTHER) as a pure JAX env: a state is one recorded row, an action a class of the
scope (:data:`SCOPES`), the reward eq. 11 ``-L(a*, a) + [a == a*] (lambda1 tau^(T_capture - t) -
lambda2 tau^(T_goal - t))``, the next state eq. 12 (the demonstration's next row on a match, else
the end). Starts are class-balanced (:func:`class_probs_for`). Contract of ``DiscreteProbeEnv``
(one agent, same-step autoreset); status 1 = matched to the chain's end, 2 = mismatch, 4 = time-out.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxsoccer.game import spaces
from jaxsoccer.registry import register

IN_GAME, GOAL, CAPTURED, OUT_OF_BOUNDS, OUT_OF_TIME = 0, 1, 2, 3, 4
HANDOVER = 4
SCOPES = ("block1_full", "block1_reduced", "block2", "flat")
SPLITS = ("all", "train", "test")
_ROW_KEYS = ("obs", "block1", "block2", "trial", "cycle", "slot")
_TRIAL_KEYS = ("trial", "end_cycle", "status")
_DTYPES = {"obs": np.float32, "block1": np.int8, "block2": np.int8, "trial": np.int64, "cycle": np.int32, "slot": np.int8}
_MANIFEST_KEYS = ("shards", "num_features", "block1_classes", "block2_classes")


@dataclasses.dataclass(frozen=True, eq=False)
class Demonstrations:
    """Recorded rows sorted by (trial, slot, cycle), with their trial's end; ``next``: the row of the
    same (trial, slot) at cycle + 1, or -1 when there is none."""

    obs: np.ndarray  # (N, F) float32
    block1: np.ndarray  # (N,) int8 0..4
    block2: np.ndarray  # (N,) int8 0..1
    trial: np.ndarray  # (N,) int64
    cycle: np.ndarray  # (N,) int32
    slot: np.ndarray  # (N,) int8
    end_cycle: np.ndarray  # (N,) int32 terminal cycle of the row's trial
    end_status: np.ndarray  # (N,) int8 HFO status at the trial's end
    next: np.ndarray  # (N,) int64
    block1_names: tuple = ("POSITION", "INTERCEPT", "DASH", "TURN", "HANDOVER")
    block2_names: tuple = ("PRESS", "OTHER")

    def __len__(self):
        return int(self.obs.shape[0])


def _npz(path: Path, keys) -> dict:
    if not path.is_file():
        raise ValueError(f"missing demonstrations file {str(path)!r}")
    with np.load(path) as z:
        missing = [k for k in keys if k not in z.files]
        if missing:
            raise ValueError(f"{str(path)!r} lacks array(s) {missing}; expected {list(keys)}")
        return {k: np.asarray(z[k]) for k in keys}


def _links(trial, slot, cycle) -> np.ndarray:
    """``next`` of rows sorted by (trial, slot, cycle)."""
    same = (trial[1:] == trial[:-1]) & (slot[1:] == slot[:-1])
    dup = np.flatnonzero(same & (cycle[1:] == cycle[:-1]))
    if dup.size:
        i = dup[0]
        raise ValueError(f"duplicate demonstration row (trial {trial[i]}, slot {slot[i]}, cycle {cycle[i]}); each (trial, slot, cycle) must be recorded once")
    nxt = np.full(trial.shape, -1, np.int64)
    nxt[:-1] = np.where(same & (cycle[1:] == cycle[:-1] + 1), np.arange(1, trial.shape[0]), -1)
    return nxt


def _read_all(folder) -> Demonstrations:
    """Every finished trial's rows of a demonstrations folder, sorted and linked."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"demonstrations folder {str(folder)!r} does not exist (expected a folder with manifest.json, trials.npz and shard_*.npz)")
    mpath = folder / "manifest.json"
    if not mpath.is_file():
        raise ValueError(f"missing manifest {str(mpath)!r}; a demonstrations folder needs manifest.json with keys {list(_MANIFEST_KEYS)}")
    man = json.loads(mpath.read_text())
    missing = [k for k in _MANIFEST_KEYS if k not in man]
    if missing:
        raise ValueError(f"manifest {str(mpath)!r} lacks key(s) {missing}; required: {list(_MANIFEST_KEYS)}")
    b1, b2, nf, shards = tuple(man["block1_classes"]), tuple(man["block2_classes"]), man["num_features"], man["shards"]
    if len(b1) != 5 or len(b2) != 2:
        raise ValueError(f"manifest block1_classes must list 5 names and block2_classes 2, got {list(b1)} and {list(b2)}")
    if not isinstance(shards, list) or not shards:
        raise ValueError(f"manifest 'shards' must be a non-empty list of shard file names, got {shards!r}")
    parts = []
    for name in shards:
        d = _npz(folder / name, _ROW_KEYS)
        n = d["obs"].shape[0] if d["obs"].ndim == 2 else -1
        if d["obs"].ndim != 2 or d["obs"].shape[1] != nf:
            raise ValueError(f"shard {name!r}: obs has shape {d['obs'].shape}, expected (N, {nf}) (manifest num_features={nf})")
        bad = {k: d[k].shape for k in _ROW_KEYS[1:] if d[k].shape != (n,)}
        if bad:
            raise ValueError(f"shard {name!r}: arrays of mismatched lengths {bad}; every array must have obs's length {n}")
        parts.append(d)
    rows = {k: np.concatenate([p[k] for p in parts]) for k in _ROW_KEYS}
    for k, hi in (("block1", 4), ("block2", 1)):
        out = (rows[k] < 0) | (rows[k] > hi)
        if np.any(out):
            raise ValueError(f"{k} value {int(rows[k][out][0])} out of range; allowed 0..{hi}")
    rows = {k: v.astype(_DTYPES[k]) for k, v in rows.items()}
    tr = _npz(folder / "trials.npz", _TRIAL_KEYS)
    if not (tr["trial"].shape == tr["end_cycle"].shape == tr["status"].shape) or tr["trial"].ndim != 1:
        raise ValueError(f"trials.npz arrays must be equal-length vectors, got shapes {[tr[k].shape for k in _TRIAL_KEYS]}")
    ids, first = np.unique(tr["trial"].astype(np.int64), return_index=True)
    if ids.size != tr["trial"].size:
        raise ValueError("trials.npz lists a trial id more than once; each trial must end once")
    pos = np.clip(np.searchsorted(ids, rows["trial"]), 0, max(ids.size - 1, 0))
    keep = np.flatnonzero((ids[pos] == rows["trial"]) if ids.size else np.zeros(rows["trial"].shape, bool))  # unfinished trials dropped
    o = keep[np.lexsort((rows["cycle"][keep], rows["slot"][keep], rows["trial"][keep]))]
    rows = {k: v[o] for k, v in rows.items()}
    rows.update(end_cycle=tr["end_cycle"].astype(np.int32)[first[pos[o]]], end_status=tr["status"].astype(np.int8)[first[pos[o]]])
    late = np.flatnonzero(rows["end_cycle"] < rows["cycle"])
    if late.size:
        i = late[0]
        raise ValueError(
            f"trial {rows['trial'][i]} has a row at cycle {rows['cycle'][i]} after its end_cycle {rows['end_cycle'][i]}; end_cycle must be >= every recorded cycle"
        )
    return Demonstrations(**rows, next=_links(rows["trial"], rows["slot"], rows["cycle"]), block1_names=b1, block2_names=b2)


def _number(name, v, lo, hi, lo_open=False, what=""):
    ok = isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and math.isfinite(v) and (lo < v if lo_open else lo <= v) and v <= hi
    if not ok:
        raise ValueError(f"{name} must be a number in {'(' if lo_open else '['}{lo}, {hi}]{what}, got {v!r}")
    return float(v)


def _check_split(split, holdout_every):
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    if isinstance(holdout_every, bool) or not isinstance(holdout_every, (int, np.integer)) or holdout_every < 2:
        raise ValueError(f"holdout_every must be an integer >= 2, got {holdout_every!r}")


def select_split(demos: Demonstrations, split: str = "all", holdout_every: int = 10) -> Demonstrations:
    """The rows of whole trials: "train" (trial % holdout_every != 0), "test" (== 0) or "all"."""
    _check_split(split, holdout_every)
    held = demos.trial % holdout_every == 0
    keep = np.ones_like(held) if split == "all" else (held if split == "test" else ~held)
    if not np.any(keep):
        raise ValueError(f"no finished demonstration rows in split {split!r} (holdout_every={holdout_every}, {len(demos)} rows in all)")
    arrays = {f.name: getattr(demos, f.name) for f in dataclasses.fields(Demonstrations)}
    sub = {k: (v[keep] if isinstance(v, np.ndarray) else v) for k, v in arrays.items()}
    sub["next"] = _links(sub["trial"], sub["slot"], sub["cycle"])
    return Demonstrations(**sub)


def load_demonstrations(folder, split: str = "all", holdout_every: int = 10) -> Demonstrations:
    """Read a demonstrations folder (manifest.json, trials.npz, shards), drop unfinished trials, sort
    by (trial, slot, cycle), link each row to its next cycle and keep ``split``'s trials."""
    _check_split(split, holdout_every)
    return select_split(_read_all(folder), split, holdout_every)


def minority_classes(demos: Demonstrations, min_share: float) -> tuple:
    """Block-1 class ids (never HANDOVER) whose share of the rows is below ``min_share``."""
    _number("min_share", min_share, 0.0, 1.0)
    share = np.bincount(demos.block1.astype(np.int64), minlength=5)[:HANDOVER] / max(len(demos), 1)
    return tuple(int(c) for c in np.flatnonzero(share < min_share))


def _class_ids(demos, folded) -> tuple:
    ids = []
    for c in folded:
        if isinstance(c, str) and c in demos.block1_names:
            c = demos.block1_names.index(c)
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) or not 0 <= c < HANDOVER:
            allowed = ", ".join(f"{i}/{n}" for i, n in enumerate(demos.block1_names[:HANDOVER]))
            raise ValueError(f"cannot fold block-1 class {c!r} into HANDOVER; allowed ids/names: {allowed}")
        ids.append(int(c))
    return tuple(sorted(set(ids)))


def scope_labels(demos: Demonstrations, scope: str, folded=()) -> tuple:
    """``(row_mask (N,) bool, labels (N,) int32, class_names)`` of ``scope`` (one of :data:`SCOPES`);
    ``folded``: the block-1 classes (names or ids) that block1_reduced relabels HANDOVER."""
    if scope not in SCOPES:
        raise ValueError(f"scope must be one of {SCOPES}, got {scope!r}")
    b1, b2, n1 = demos.block1.astype(np.int32), demos.block2.astype(np.int32), demos.block1_names
    every = np.ones(b1.shape, bool)
    if scope == "block1_full":
        return every, b1, tuple(n1)
    if scope == "block2":
        return b1 == HANDOVER, b2, tuple(demos.block2_names)
    if scope == "flat":
        return every, np.where(b1 < HANDOVER, b1, HANDOVER + b2).astype(np.int32), tuple(n1[:HANDOVER]) + tuple(demos.block2_names)
    fold = _class_ids(demos, folded)
    kept = [c for c in range(HANDOVER) if c not in fold]
    remap = np.full(5, len(kept), np.int32)
    remap[kept] = np.arange(len(kept))
    return every, remap[b1], tuple(n1[c] for c in kept) + (n1[HANDOVER],)


def scope_next(demos: Demonstrations, row_mask: np.ndarray) -> np.ndarray:
    """``next`` restricted to a scope: -1 (terminal) where the next row is outside ``row_mask``."""
    nxt = demos.next
    ok = row_mask & (nxt >= 0) & row_mask[np.clip(nxt, 0, None)]
    return np.where(ok, nxt, -1)


def class_probs_for(labels_in_scope, num_classes: int, balance: float) -> np.ndarray:
    """Start-class probabilities ``p_c ~ share_c^(1 - balance)`` over the classes present (0 for the
    others): balance 0 = natural frequencies, 1 = uniform over the classes present."""
    balance = _number("balance", balance, 0.0, 1.0, what=" (0 = natural class frequencies, 1 = uniform over classes)")
    labels = np.asarray(labels_in_scope, np.int64).reshape(-1)
    if labels.size == 0 or labels.min() < 0 or labels.max() >= num_classes:
        raise ValueError(f"labels_in_scope must be a non-empty array of ids in 0..{num_classes - 1}, got {labels.size} labels")
    counts = np.bincount(labels, minlength=num_classes).astype(np.float64)
    p = np.where(counts > 0, (counts / counts.sum()) ** (1.0 - balance), 0.0)
    return (p / p.sum()).astype(np.float32)


@struct.dataclass
class OLEParams:
    obs: jax.Array  # (N, F) float32 features of every row
    label: jax.Array  # (N,) int32 demonstrated class in the scope
    next: jax.Array  # (N,) int32 next row inside the scope, -1 terminal
    capture_dt: jax.Array  # (N,) float32 T_capture - t, +inf when the trial did not end CAPTURED
    goal_dt: jax.Array  # (N,) float32 T_goal - t, +inf when the trial did not end in a GOAL
    lambda1: jax.Array  # () weight of the capture bonus
    lambda2: jax.Array  # () weight of the goal penalty
    tau: jax.Array  # () delay discount
    max_steps: jax.Array  # () int32 time limit (truncation)
    class_probs: jax.Array  # (C,) float32 start-class probabilities
    class_start: jax.Array  # (C,) int32 offset of each class in ``order``
    class_count: jax.Array  # (C,) int32 rows of each class
    order: jax.Array  # (M,) int32 the scope's rows grouped by label


@struct.dataclass
class OLEState:
    row: jax.Array  # (1,) int32 current demonstration row
    t: jax.Array  # () int32 steps taken in this episode
    goals: jax.Array  # (1,) int32 demonstrations matched to their end in this episode


class OfflineLearningEnv:
    """Imitation MDP over recorded demonstration rows (one agent, ``C`` discrete actions)."""

    def __init__(self, num_classes: int, num_features: int, class_names=(), scope: str = "block1_reduced", low=-np.inf, high=np.inf):
        self.num_agents, self.num_actions, self.obs_dim = 1, int(num_classes), int(num_features)
        self.class_names, self.scope = tuple(class_names), scope
        self.low, self.high = low, high

    def action_space(self, params=None):
        return spaces.Discrete(self.num_actions, shape=(self.num_agents,))

    def observation_space(self, params=None):
        return spaces.Box(self.low, self.high, (self.num_agents, self.obs_dim))

    def _draw(self, key, params):
        """A start row: a class by ``class_probs``, then a row uniformly within it."""
        kc, kr = jax.random.split(key)
        c = jax.random.categorical(kc, jnp.log(params.class_probs))
        u = jax.random.randint(kr, (), 0, jnp.maximum(params.class_count[c], 1))
        return params.order[params.class_start[c] + u].astype(jnp.int32)[None]

    def reset(self, key, params):
        row = self._draw(key, params)
        z = jnp.zeros((self.num_agents,), jnp.int32)
        return params.obs[row], OLEState(row=row, t=jnp.int32(0), goals=z)

    def action_mask(self, state, params=None):
        return jnp.ones((self.num_agents, self.num_actions), bool)

    def reward_terms(self, row, action, params):
        """``(imitation, delayed)`` parts of eq. 11 for rows ``row`` and actions ``action``."""
        match = jnp.asarray(action, jnp.int32) == params.label[row]
        decay = lambda dt: jnp.where(jnp.isfinite(dt), params.tau**dt, 0.0)  # tau^inf = 0, also for tau = 1
        delayed = params.lambda1 * decay(params.capture_dt[row]) - params.lambda2 * decay(params.goal_dt[row])
        return jnp.where(match, 0.0, -1.0).astype(jnp.float32), jnp.where(match, delayed, 0.0).astype(jnp.float32)

    def step(self, key, state, action, params):
        action = jnp.asarray(action, jnp.int32).reshape((self.num_agents,))
        row = state.row
        imitation, delayed = self.reward_terms(row, action, params)
        r = imitation + delayed
        match, nxt = action == params.label[row], params.next[row]
        end = ~match | (nxt < 0)
        terminated = jnp.any(end)
        t = state.t + 1
        truncated = (t >= params.max_steps) & ~terminated
        done = terminated | truncated
        chain_end = match & (nxt < 0)
        goals = state.goals + chain_end.astype(jnp.int32)
        nsc = jnp.where(end, 0, nxt)
        final_obs = jnp.where(end[:, None], 0.0, params.obs[nsc]).astype(jnp.float32)
        status = jnp.where(terminated, jnp.where(jnp.any(chain_end), GOAL, CAPTURED), jnp.where(truncated, OUT_OF_TIME, IN_GAME)).astype(jnp.int32)
        row_new = jnp.where(done, self._draw(key, params), nsc).astype(jnp.int32)
        ones = jnp.ones((self.num_agents, self.num_actions), bool)
        z = jnp.zeros((self.num_agents,), jnp.int32)
        info = {
            "final_obs": final_obs,
            "status": status,
            "action_mask": ones,
            "final_action_mask": ones,
            "episode_stats": {"length": t.astype(jnp.int32), "goals": goals, "passes": z, "assists": z},
            "reward_terms": {"imitation": imitation, "delayed": delayed},
        }
        new_state = OLEState(row=row_new, t=jnp.where(done, 0, t).astype(jnp.int32), goals=jnp.where(done, 0, goals))
        return params.obs[row_new].astype(jnp.float32), new_state, r, terminated, truncated, info


_CACHE: dict = {}


def _cached(folder, split, holdout_every) -> Demonstrations:
    """``load_demonstrations`` memoised per (folder, split, holdout_every) and the manifest's mtime."""
    path = Path(folder).resolve()
    key = (str(path), split, int(holdout_every), (path / "manifest.json").stat().st_mtime_ns if (path / "manifest.json").is_file() else None)
    if key not in _CACHE:
        _CACHE[key] = load_demonstrations(path, split, holdout_every)
    return _CACHE[key]


def make_ole(
    data, scope="block1_reduced", split="train", lambda1=0.0, lambda2=0.0, tau=0.95, balance=0.5, min_share=0.05, folded=None, max_steps=200, holdout_every=10
):
    """``(env, params)`` of the OLE over ``data`` (a demonstrations folder or :class:`Demonstrations`).

    ``folded=None`` in block1_reduced folds :func:`minority_classes` (share < ``min_share``) of the
    train split, so the train and test envs share one action set."""
    _check_split(split, holdout_every)
    lambda1 = _number("lambda1", lambda1, 0.0, math.inf, what=" (weight of the capture bonus)")
    lambda2 = _number("lambda2", lambda2, 0.0, math.inf, what=" (weight of the goal penalty)")
    tau = _number("tau", tau, 0.0, 1.0, lo_open=True)
    balance = _number("balance", balance, 0.0, 1.0, what=" (0 = natural class frequencies, 1 = uniform over classes)")
    min_share = _number("min_share", min_share, 0.0, 1.0)
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or not 1 <= max_steps < 2**31:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
    if folded is not None and scope != "block1_reduced":
        raise ValueError(f"folded applies to scope 'block1_reduced' only; got folded={folded!r} with scope {scope!r}")
    if folded is not None and (isinstance(folded, (str, int)) or not hasattr(folded, "__iter__")):
        raise ValueError(f"folded must be None or a list of block-1 class names or ids, got {folded!r}")
    if not isinstance(data, (Demonstrations, str, Path)):
        raise ValueError(f"data must be a demonstrations folder (str or Path) or a Demonstrations, got {type(data).__name__}")
    pick = lambda s: select_split(data, s, holdout_every) if isinstance(data, Demonstrations) else _cached(data, s, holdout_every)
    demos = pick(split)
    if scope == "block1_reduced" and folded is None:
        try:
            folded = minority_classes(pick("train"), min_share)
        except ValueError:  # no train trials: the requested split decides
            folded = minority_classes(demos, min_share)
    mask, labels, names = scope_labels(demos, scope, () if folded is None else folded)
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        raise ValueError(f"scope {scope!r} has no demonstration rows in split {split!r}")
    num = len(names)
    lab = labels[idx]
    count = np.bincount(lab, minlength=num)
    inf = np.float32(np.inf)
    dt = (demos.end_cycle - demos.cycle).astype(np.float32)
    params = OLEParams(
        obs=jnp.asarray(demos.obs, jnp.float32),
        label=jnp.asarray(labels, jnp.int32),
        next=jnp.asarray(scope_next(demos, mask), jnp.int32),
        capture_dt=jnp.asarray(np.where(demos.end_status == CAPTURED, dt, inf)),
        goal_dt=jnp.asarray(np.where(demos.end_status == GOAL, dt, inf)),
        lambda1=jnp.float32(lambda1),
        lambda2=jnp.float32(lambda2),
        tau=jnp.float32(tau),
        max_steps=jnp.int32(max_steps),
        class_probs=jnp.asarray(class_probs_for(lab, num, balance)),
        class_start=jnp.asarray(np.cumsum(count) - count, jnp.int32),
        class_count=jnp.asarray(count, jnp.int32),
        order=jnp.asarray(idx[np.argsort(lab, kind="stable")], jnp.int32),
    )
    env = OfflineLearningEnv(num, demos.obs.shape[1], names, scope, low=demos.obs.min(axis=0), high=demos.obs.max(axis=0))
    return env, params


_MAKE_KEYS = frozenset(inspect.signature(make_ole).parameters)


def _factory(**overrides):
    bad = sorted(set(overrides) - _MAKE_KEYS)
    if bad:
        raise ValueError(f"unknown override(s) {bad} for scenario 'ole'; allowed: {sorted(_MAKE_KEYS)}")
    if overrides.get("data") is None:
        raise ValueError("scenario 'ole' needs data=<demonstrations folder>")
    return make_ole(**overrides)


_factory.override_keys = {"OLE": _MAKE_KEYS}
register("ole", _factory, overwrite=True)
