"""Demonstrations at scale: the scripted defence's decisions, logged from scripted-vs-scripted
HFO defense trials (seed 000's expert logs).

    python -m jaxsoccer.imitation.record --scenario 3v3 --decisions 2000000 --out demos/3v3

Every cycle of every game, for every agent2d field defender whose decision module runs (it cannot
kick the ball and is not frozen; ``behaviours.defence_module``), one row: its features
(``game.defence_decisions.defender_features``, from the state it decided in), the expert's
block-1 decision and its block-2 decision in that state, the trial id, the cycle within the trial
and the defender's slot. Trials are numbered per game and recording segment (unique in a folder);
the end of every trial that ends while recording (its last cycle and HFO status: a capture is the
defence's success, a goal its failure) goes to ``trials.npz``. Rows of a trial still running when
recording stops stay in the shards and are dropped by the loader (``imitation.ole``).

Files: ``shard_NNNNN.npz`` (``obs`` float32 (N, F), ``block1`` / ``block2`` / ``slot`` int8,
``trial`` int64, ``cycle`` int32), ``trials.npz`` (``trial``, ``end_cycle``, ``status``) and
``manifest.json`` (scenario, feature names, class names, counts, class shares, decisions/s),
each written atomically; the manifest last, so a folder with a manifest is complete.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
from typing import Dict, List, Optional

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from jaxsoccer import registry
from jaxsoccer.behaviours.defence_module import BLOCK1, BLOCK2
from jaxsoccer.game.defence_decisions import defender_features, feature_count, feature_names
from jaxsoccer.util.files import atomic_write_bytes, atomic_write_text
from jaxsoccer.util.provenance import code_version

TRIAL_STRIDE = 1 << 24  # trial id = game index * TRIAL_STRIDE + the game's trial number
MANIFEST = "manifest.json"


def recording_env(scenario: str, **overrides):
    """(env, params) of ``scenario`` with every player scripted (agent2d offense and defense)."""
    env, _ = registry.make(scenario)
    cfg = env.cfg
    if cfg.defense_agents + cfg.defense_npcs < 2:
        raise ValueError(f"scenario {scenario!r} has {cfg.defense_agents + cfg.defense_npcs} defender(s); recording needs >= 2 (a goalie and a field defender)")
    sizes = dict(
        offense_agents=0,
        offense_npcs=cfg.offense_agents + cfg.offense_npcs,
        defense_agents=0,
        defense_npcs=cfg.defense_agents + cfg.defense_npcs,
        offense_team="agent2d",
        defense_team="agent2d",
    )
    sizes.update(overrides)
    return registry.make(scenario, **sizes)


def field_defenders(layout) -> List[int]:
    """Slots of the defenders the decision module runs for (scripted, not the goalie)."""
    return [s for s in layout.defense_slots if not layout.goalie[s] and not layout.is_agent[s]]


def make_chunk(env, params, num_envs: int, cycles: int):
    """A jitted ``chunk(states, key) -> (states, rows, ends)`` that plays ``cycles`` cycles of
    ``num_envs`` games: ``rows`` (features (T, E, D, F), block1 / block2 (T, E, D), trial number
    and cycle (T, E)) and ``ends`` (ended (T, E), trial number, last cycle, status)."""
    slots = jnp.asarray(field_defenders(env.layout), jnp.int32)
    no_action = jnp.zeros((0,), jnp.int32)

    def one(st, key):
        feats = jax.vmap(lambda s: defender_features(st.world, env.layout, s))(slots)
        _, nxt, _, term, trunc, info = env.step(key, st, no_action, params)
        dec = info["defense_decisions"][slots]
        row = (feats, dec[:, 0], dec[:, 1], st.trials, st.trial_time)
        end = (term | trunc, st.trials, st.trial_time, info["status"])
        return nxt, (row, end)

    def chunk(states, key):
        keys = jax.random.split(key, cycles * num_envs).reshape(cycles, num_envs, -1)

        def body(sts, ks):
            return jax.vmap(one)(sts, ks)

        return jax.lax.scan(body, states, keys)

    return jax.jit(chunk, donate_argnums=0)


def _npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def complete(out: str, settings: Dict) -> bool:
    """True when ``out`` holds a finished recording with these settings."""
    path = os.path.join(out, MANIFEST)
    if not os.path.exists(path):
        return False
    with open(path) as f:
        man = json.load(f)
    return man.get("settings") == settings


def record(
    out: str,
    scenario: str = "3v3",
    decisions: int = 2_000_000,
    num_envs: int = 2048,
    cycles: int = 100,
    seed: int = 0,
    force: bool = False,
    progress: bool = True,
    log=lambda s: print(s, file=sys.stderr),
) -> Dict:
    """Record at least ``decisions`` rows into ``out`` (see the module docstring); returns the
    manifest. A folder that already holds the same finished recording is kept as it is (``force``
    records again); one with another recording is refused."""
    for name, v, lo in (("decisions", decisions, 1), ("num_envs", num_envs, 1), ("cycles", cycles, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"record: {name} = {v!r}; allowed: an integer >= {lo}")
    settings = {"scenario": scenario, "decisions": int(decisions), "num_envs": int(num_envs), "cycles": int(cycles), "seed": int(seed)}
    if not force and complete(out, settings):
        with open(os.path.join(out, MANIFEST)) as f:
            return json.load(f)
    if os.path.exists(os.path.join(out, MANIFEST)) and not force:
        raise ValueError(f"{out!r} holds a different recording (its manifest.json); pass force=True (--force) to replace it, or choose another folder")
    env, params = recording_env(scenario)
    D = len(field_defenders(env.layout))
    if D == 0:
        raise ValueError(f"scenario {scenario!r} has no scripted field defender to record")
    os.makedirs(out, exist_ok=True)
    for f in os.listdir(out):  # a previous, unfinished or replaced recording
        if f.startswith("shard_") or f in ("trials.npz", MANIFEST):
            os.remove(os.path.join(out, f))
    chunk = make_chunk(env, params, num_envs, cycles)
    key = jax.random.PRNGKey(seed)
    key, k0 = jax.random.split(key)
    _, states = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(k0, num_envs), params)
    game = np.arange(num_envs, dtype=np.int64)[None, :] * TRIAL_STRIDE
    shards, counts1, counts2 = [], np.zeros(len(BLOCK1), np.int64), np.zeros(len(BLOCK2), np.int64)
    ends: List[np.ndarray] = []
    n_rows, t0, compile_s = 0, time.time(), None
    bar = tqdm(total=decisions, unit="dec", unit_scale=True, disable=not progress, desc=f"record {scenario}")
    while n_rows < decisions:
        key, k = jax.random.split(key)
        tc = time.time()
        states, (row, end) = chunk(states, k)
        feats, b1, b2, trial, cyc = jax.device_get(row)
        if compile_s is None:
            compile_s = time.time() - tc
            t0 = time.time()
        runs = b1 >= 0  # (T, E, D)
        tid = np.broadcast_to((game + trial)[:, :, None], runs.shape)
        slot = np.broadcast_to(np.asarray(field_defenders(env.layout), np.int8), runs.shape)
        arrays = dict(
            obs=feats[runs].astype(np.float32),
            block1=b1[runs].astype(np.int8),
            block2=b2[runs].astype(np.int8),
            trial=tid[runs].astype(np.int64),
            cycle=np.broadcast_to(cyc[:, :, None], runs.shape)[runs].astype(np.int32),
            slot=slot[runs],
        )
        name = f"shard_{len(shards):05d}.npz"
        atomic_write_bytes(os.path.join(out, name), _npz_bytes(**arrays))
        shards.append(name)
        counts1 += np.bincount(arrays["block1"], minlength=len(BLOCK1))
        counts2 += np.bincount(arrays["block2"][arrays["block1"] == BLOCK1.index("handover")], minlength=len(BLOCK2))
        done, e_trial, e_cyc, e_status = jax.device_get(end)
        ends.append(np.stack([(game + e_trial)[done], e_cyc[done].astype(np.int64), e_status[done].astype(np.int64)], -1))
        n_rows += len(arrays["block1"])
        bar.update(len(arrays["block1"]))
    bar.close()
    wall = time.time() - t0
    tr = np.concatenate(ends, 0) if ends else np.zeros((0, 3), np.int64)
    atomic_write_bytes(
        os.path.join(out, "trials.npz"), _npz_bytes(trial=tr[:, 0].astype(np.int64), end_cycle=tr[:, 1].astype(np.int32), status=tr[:, 2].astype(np.int8))
    )
    statuses = {s: int(np.sum(tr[:, 2] == v)) for s, v in (("goal", 1), ("captured", 2), ("out_of_bounds", 3), ("out_of_time", 4))}
    man = {
        "settings": settings,
        "scenario": env.cfg.name,
        "defender_slots": field_defenders(env.layout),
        "num_features": feature_count(env.layout),
        "feature_names": list(feature_names(env.layout)),
        "block1_classes": list(BLOCK1),
        "block2_classes": list(BLOCK2),
        "shards": shards,
        "decisions": int(n_rows),
        "trials_ended": int(len(tr)),
        "trial_status": statuses,
        "block1_counts": dict(zip(BLOCK1, map(int, counts1))),
        "block1_shares": dict(zip(BLOCK1, (float(c) for c in counts1 / max(n_rows, 1)))),
        "block2_counts_after_handover": dict(zip(BLOCK2, map(int, counts2))),
        "env_steps": int(len(shards) * cycles * num_envs),
        "compile_s": round(float(compile_s or 0.0), 2),
        "record_s": round(wall, 2),
        "decisions_per_s": round(n_rows / max(wall, 1e-9), 1),
        "code_version": code_version(),
    }
    atomic_write_text(os.path.join(out, MANIFEST), json.dumps(man, indent=1) + "\n")
    log(
        f"recorded {n_rows:,} decisions ({len(tr):,} finished trials) in {wall:.1f} s after {man['compile_s']} s compiling: "
        f"{man['decisions_per_s']:,.0f} decisions/s; block 1 shares " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in man["block1_shares"].items())
    )
    return man


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m jaxsoccer.imitation.record", description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--scenario", default="3v3", help="a scenario with >= 2 defenders (3v3, 4v5, ...); every player is scripted")
    p.add_argument("--decisions", type=int, default=2_000_000, help="rows to record (at least)")
    p.add_argument("--num-envs", type=int, default=2048, help="games played at once")
    p.add_argument("--cycles", type=int, default=100, help="cycles per shard")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="the demonstrations folder")
    p.add_argument("--force", action="store_true", help="replace a different recording in --out")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        record(a.out, a.scenario, a.decisions, a.num_envs, a.cycles, a.seed, a.force)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
