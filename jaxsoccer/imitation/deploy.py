"""Learned decision modules deployed inside the env, and their evaluation as a team.

A deployed module is a defense-module hook (``game.hooks``) that the scripted agent2d field
defenders call every cycle (``EnvConfig.defense_module``) with their features; its Q-networks'
weights travel in ``EnvParams.defense_module_params`` (traced, so every configuration of one kind
shares one compiled program). Kinds (seed 000's Tables 3-4):

* ``expert``: the scripted module (Baseline 1); ``always_handover``: block 1 switched off, every
  decision handed over to the expert's block 2 (Baseline 2);
* ``block1``: a block-1 network, the expert's block 2 where it hands over;
* ``block2``: the expert's block 1, a block-2 network where it hands over;
* ``structured``: a block-1 network, then a block-2 network where it hands over (the expert's
  structure kept);
* ``flat``: one network over block 1's non-handover classes and block 2's (``defence_module.FLAT``).

A network's outputs are the classes of the scope it was trained on (``imitation.ole``), mapped back
to the module's decisions by name.

Evaluation (:func:`evaluate_team`): scripted offense against the deployed defence, ``trials``
trials in "games" of ``game_trials`` consecutive trials of one env; per game the captures (the
defence's "score"), the goals conceded and their difference.
"""

from __future__ import annotations

import time
from typing import Dict, Optional, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from scipy import stats

from jaxsoccer.behaviours import defence_module as dm
from jaxsoccer.evaluate import load_run
from jaxsoccer.game import hooks
from jaxsoccer.game.state import CAPTURED_BY_DEFENSE, GOAL
from jaxsoccer.imitation.record import recording_env
from jaxsoccer.util.stats import wilson_interval

KINDS = ("expert", "always_handover", "block1", "block2", "structured", "flat")


def class_decisions(scope: str, class_names: Sequence[str]):
    """(block 1, block 2) int32 arrays (C,) of a scope's output classes; -1 = keep the expert's."""
    names = [str(c).lower() for c in class_names]
    if scope == "block2":
        return np.full(len(names), dm.HANDOVER, np.int32), np.array([dm.BLOCK2.index(n) for n in names], np.int32)
    if scope == "flat":
        b1 = np.array([dm.BLOCK1.index(n) if n in dm.BLOCK1 else dm.HANDOVER for n in names], np.int32)
        b2 = np.array([dm.BLOCK2.index(n) if n in dm.BLOCK2 else -1 for n in names], np.int32)
        return b1, b2
    return np.array([dm.BLOCK1.index(n) for n in names], np.int32), np.full(len(names), -1, np.int32)


class Net:
    """One trained Q-network as a deployable decision: its learner (static) and the class map."""

    def __init__(self, learner, scope: str, class_names: Sequence[str]):
        self.learner, self.scope, self.class_names = learner, scope, tuple(class_names)
        self.b1, self.b2 = class_decisions(scope, class_names)

    def decide(self, params, feats, b1, b2):
        """(block 1, block 2) from the greedy class on ``feats`` (F,); the expert's where the class keeps it."""
        q = self.learner.q_values(params, feats[None, None, None, :].astype(jnp.float32))[0, 0]
        c = jnp.argmax(q)
        n1, n2 = jnp.asarray(self.b1)[c], jnp.asarray(self.b2)[c]
        return jnp.where(n1 >= 0, n1, b1).astype(jnp.int32), jnp.where(n2 >= 0, n2, b2).astype(jnp.int32)


def module_hook(kind: str, nets: Dict[str, Net]):
    """The hook function of ``kind`` over ``nets`` ({'block1': Net, 'block2': Net} / {'flat': Net}),
    reading ``{name: network params}`` as its module params (None for the expert)."""
    if kind not in KINDS:
        raise ValueError(f"deployed module kind {kind!r}; allowed: {', '.join(KINDS)}")
    need = {"block1": ("block1",), "block2": ("block2",), "structured": ("block1", "block2"), "flat": ("flat",)}.get(kind, ())
    missing = [n for n in need if n not in nets]
    if missing:
        raise ValueError(f"deployed module {kind!r} needs the network(s) {missing}; given {sorted(nets)}")
    if kind == "expert":
        return None

    def hook(mp, feats, b1, b2):
        if kind == "always_handover":
            return jnp.int32(dm.HANDOVER), b2
        if kind == "flat":
            return nets["flat"].decide(mp["flat"], feats, b1, b2)
        if kind in ("block1", "structured"):
            b1, _ = nets["block1"].decide(mp["block1"], feats, b1, b2)
        if kind in ("block2", "structured"):
            _, b2 = nets["block2"].decide(mp["block2"], feats, b1, b2)
        return b1, b2

    return hook


_ENVS: Dict = {}


def deployed_env(scenario: str, kind: str, nets: Dict[str, Net]):
    """(env, params) of ``scenario`` (every player scripted) with the module ``kind`` deployed.
    Networks of the same kind, scopes and classes share one env (their weights are traced
    parameters), so evaluating several of them compiles the env step once."""
    hook = module_hook(kind, nets)
    if hook is None:
        return recording_env(scenario)
    name = f"imitation.{scenario}.{kind}." + ".".join(f"{k}:{v.scope}:{'|'.join(v.class_names)}" for k, v in sorted(nets.items()))
    if name not in _ENVS:
        hooks.register_defense_module(name, hook, overwrite=True)
        _ENVS[name] = recording_env(scenario, defense_module=name)
    return _ENVS[name]


def _chunk_fn(env, num_envs: int, cycles: int):
    none = jnp.zeros((0,), jnp.int32)

    def chunk(states, key, params):
        keys = jax.random.split(key, cycles * num_envs).reshape(cycles, num_envs, -1)

        def body(sts, ks):
            _, nxt, _, term, trunc, info = jax.vmap(lambda k, s: env.step(k, s, none, params))(ks, sts)
            return nxt, (term | trunc, info["status"])

        return jax.lax.scan(body, states, keys)

    return jax.jit(chunk, donate_argnums=0)


_CHUNKS: Dict = {}


def evaluate_team(
    env, params, trials: int = 16_000, game_trials: int = 20, num_envs: int = 800, seed: int = 2026, cycles: int = 200, module_params=None
) -> Dict:
    """Play ``trials`` trials (``num_envs`` games in parallel, each ``trials / num_envs`` consecutive
    trials) and group them into games of ``game_trials``; returns per-game arrays (``scored`` =
    captures, ``conceded`` = goals, ``diff``) and the per-trial status counts."""
    for nm, v in (("trials", trials), ("game_trials", game_trials), ("num_envs", num_envs), ("cycles", cycles)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"evaluate_team: {nm} = {v!r}; allowed: an integer >= 1")
    per_env = -(-trials // num_envs)
    per_env = -(-per_env // game_trials) * game_trials  # whole games per env
    params = params if module_params is None else params.replace(defense_module_params=module_params)
    ck = (id(env), num_envs, cycles)
    if ck not in _CHUNKS:
        _CHUNKS[ck] = (env, _chunk_fn(env, num_envs, cycles))
    chunk = _CHUNKS[ck][1]
    key = jax.random.PRNGKey(seed)
    key, k0 = jax.random.split(key)
    _, states = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(k0, num_envs), params)
    outcomes = [[] for _ in range(num_envs)]
    t0, steps = time.time(), 0
    while min(len(o) for o in outcomes) < per_env:
        key, k = jax.random.split(key)
        states, (done, status) = chunk(states, k, params)
        done, status = np.asarray(done), np.asarray(status)
        steps += cycles * num_envs
        for e in np.flatnonzero(done.any(0)):
            outcomes[e].extend(status[done[:, e], e].tolist())
    st = np.array([o[:per_env] for o in outcomes], np.int64)  # (E, per_env) statuses in play order
    games = st.reshape(num_envs * (per_env // game_trials), game_trials)
    scored = (games == CAPTURED_BY_DEFENSE).sum(1)
    conceded = (games == GOAL).sum(1)
    return {
        "trials": int(st.size),
        "games": int(games.shape[0]),
        "scored": scored,
        "conceded": conceded,
        "diff": scored - conceded,
        "status_counts": {int(s): int((st == s).sum()) for s in np.unique(st)},
        "env_steps": int(steps),
        "wall_s": time.time() - t0,
    }


def load_net(run_dir: str, scope: str, class_names: Sequence[str], point: int = 0, seed: int = 0):
    """(Net, params) of a training run on the OLE (``python -m jaxsoccer.train`` folder)."""
    trainer, policy, _ = load_run(run_dir)
    params = jax.tree.map(lambda x: jnp.asarray(x[point, seed]), policy)
    return Net(trainer.learner, scope, class_names), params


def predict(net: Net, params, obs: np.ndarray, batch: int = 65536) -> np.ndarray:
    """Greedy class of every row of ``obs`` (N, F)."""
    f = jax.jit(lambda p, o: jnp.argmax(net.learner.q_values(p, o[:, None, None, :])[:, 0], -1))
    out = [np.asarray(f(params, jnp.asarray(obs[i : i + batch], jnp.float32))) for i in range(0, len(obs), batch)]
    return np.concatenate(out) if out else np.zeros((0,), np.int64)


def class_report(labels: np.ndarray, preds: np.ndarray, names: Sequence[str]) -> Dict:
    """Per-class precision, recall, F1 and support, accuracy and macro F1 (Tables 1-2's shape)."""
    C = len(names)
    cm = np.zeros((C, C), np.int64)
    np.add.at(cm, (np.asarray(labels, np.int64), np.asarray(preds, np.int64)), 1)
    tp = np.diag(cm).astype(float)
    prec = np.divide(tp, cm.sum(0), out=np.zeros(C), where=cm.sum(0) > 0)
    rec = np.divide(tp, cm.sum(1), out=np.zeros(C), where=cm.sum(1) > 0)
    f1 = np.divide(2 * prec * rec, prec + rec, out=np.zeros(C), where=(prec + rec) > 0)
    per = {n: {"precision": float(prec[k]), "recall": float(rec[k]), "f1": float(f1[k]), "support": int(cm[k].sum())} for k, n in enumerate(names)}
    present = cm.sum(1) > 0
    return {
        "classes": per,
        "accuracy": float(tp.sum() / max(cm.sum(), 1)),
        "macro_f1": float(f1[present].mean()) if present.any() else 0.0,
        "confusion": cm.tolist(),
    }


def game_summary(res: Dict, baseline: Optional[Dict] = None) -> Dict:
    """Mean and standard error of the per-game score, conceded and difference, the games' win /
    draw / loss rates, goals conceded per trial with its Wilson 95 % interval, and (``baseline``)
    two-sided Mann-Whitney U tests of the three per-game values against it."""
    out = {"trials": res["trials"], "games": res["games"]}
    for k in ("scored", "conceded", "diff"):
        x = np.asarray(res[k], float)
        out[k] = {"mean": float(x.mean()), "se": float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0}
    d = np.asarray(res["diff"])
    out.update(win=float((d > 0).mean()), draw=float((d == 0).mean()), loss=float((d < 0).mean()))
    goals = int(np.sum(res["conceded"]))
    lo, hi = wilson_interval(goals, res["trials"])
    out["goals_per_trial"] = {"rate": goals / res["trials"], "ci95": [lo, hi]}
    caps = int(np.sum(res["scored"]))
    out["captures_per_trial"] = {"rate": caps / res["trials"], "ci95": list(wilson_interval(caps, res["trials"]))}
    if baseline is not None:
        out["vs_baseline"] = {
            k: {"u": float(t.statistic), "p": float(t.pvalue)}
            for k in ("scored", "conceded", "diff")
            for t in [stats.mannwhitneyu(np.asarray(res[k]), np.asarray(baseline[k]), alternative="two-sided")]
        }
    return out
