"""Feature conformance: rebuild every recorded HFO observation's world and compare jaxsoccer's
feature vector with the one HFO returned (``shared/conformance/README.md`` section 2).

``run(files, verbose=False) -> (ok, report)`` is what ``python -m jaxsoccer.conformance`` calls
for ``*.jsonl`` feature files; it can also be run directly:
``python -m jaxsoccer.conformance.features FILE_OR_DIR ... [--verbose]``.

For each record (one observation of the agent, format in the README):

* the world is rebuilt from the record's true state: ball and players (positions, post-decay
  velocities, body angles in degrees -> radians, stamina, side / unum / goalie), the agent's
  collision flags from its ``state_hex`` (0x400 ball, 0x800 player, 0x10000 post) and the frozen /
  tackling state from the tackle bits (0x1000 / 0x2000) or the foul-charge bit (0x20000) -- for the
  agent (feature 8) and for the opponents (the opponent-control rule skips tacklers);
* the Layout comes from the record's players (offense ascending unum, then defense), the agent is
  the player with ``is_agent``;
* the vector is computed with the env's own code (:func:`jaxsoccer.game.features.high_level` /
  :func:`~jaxsoccer.game.features.low_level`, HFO's faithful defense low-level set), in float64.

Judging (README "Judging a feature match"): every entry within 1e-3, except the velocity-direction
entries of the low-level set (self 2-3, ball 56-57, each player block's 6-7), whose tolerance is
1e-3 + 7e-5 / |v| with |v| the recorded speed of that object, and which are skipped when
|v| < 1e-4. The last-action entry is left out of the match (its -1 entries are listed
separately). Records left out of the pass share, and reported separately:

* first-of-trial records (the known reset-lag cases, spec 3.1): the first record of an episode
  when it is the run's first cycle (cycle <= 1) or a reset frame (every recorded velocity exactly 0);
* the frozen ambiguity: a low-level record whose only mismatch is feature 8 while the agent's
  tackle bits are shown (the tenth frame after a tackle; the README counts it as known).

A file PASSES when at least 97 % of its remaining records match every compared entry. Failing
records (episode, cycle, the entries off) are listed with ``verbose`` or when a file fails.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
from typing import Dict, List, Tuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.conformance.precision import x64
from jaxsoccer.conformance.report import json_target_ok, write_json_report
from jaxsoccer.game import features as F
from jaxsoccer.game.params import Layout

TOL = 1e-3
VEL_ROUNDING = 7e-5  # rad * (m/cycle): the recorded velocity rounding's effect on a direction
VEL_SKIP = 1e-4  # m/cycle: below this the recorded velocity carries no direction
PASS_SHARE = 0.97

BIT_BALL, BIT_PLAYER, BIT_POST = 0x400, 0x800, 0x10000
BIT_TACKLE, BIT_TACKLE_FAULT, BIT_FOUL = 0x1000, 0x2000, 0x20000


# ------------------------------------------------------------------------------- records


def load_records(path) -> List[dict]:
    """The records of one ``.jsonl`` feature file (blank lines ignored)."""
    out = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}:{n}: not a JSON record ({e})") from None
    return out


def _hex(p) -> int:
    v = p.get("state_hex", "0x1")
    return int(v, 16) if isinstance(v, str) else int(v)


def _slots(rec):
    """Players in Layout order: offense ('l') ascending unum, then defense ('r') ascending unum."""
    return sorted(rec["players"], key=lambda p: (p["side"] != "l", int(p["unum"])))


def layout_of(rec):
    """A :class:`jaxsoccer.game.params.Layout` for the record's players (the agent is ``is_agent``)."""

    ps = _slots(rec)
    side = tuple(1 if p["side"] == "l" else -1 for p in ps)
    agents = [i for i, p in enumerate(ps) if p.get("is_agent")]
    if len(agents) != 1:
        raise ValueError(f"record (episode {rec.get('episode')}, cycle {rec.get('cycle')}) has {len(agents)} players marked is_agent; expected 1")
    goalie = tuple(bool(p.get("goalie", False)) for p in ps)
    gs = [i for i, g in enumerate(goalie) if g and side[i] < 0]
    return Layout(
        side=side,
        unum=tuple(int(p["unum"]) for p in ps),
        goalie=goalie,
        is_agent=tuple(i in agents for i in range(len(ps))),
        agent_slots=tuple(agents),
        npc_slots=tuple(i for i in range(len(ps)) if i not in agents),
        offense_slots=tuple(i for i, s in enumerate(side) if s > 0),
        defense_slots=tuple(i for i, s in enumerate(side) if s < 0),
        goalie_slot=gs[0] if gs else -1,
    )


def world_arrays(rec) -> Dict[str, np.ndarray]:
    """The world fields a record determines, as float64 / int / bool numpy arrays (Layout order)."""
    ps = _slots(rec)
    fl = np.array([_hex(p) for p in ps], np.int64)
    b = rec["ball"]
    return dict(
        ball_pos=np.array([b["x"], b["y"]], np.float64),
        ball_vel=np.array([b["vx"], b["vy"]], np.float64),
        pos=np.array([[p["x"], p["y"]] for p in ps], np.float64),
        vel=np.array([[p["vx"], p["vy"]] for p in ps], np.float64),
        body=np.radians(np.array([p["body_deg"] for p in ps], np.float64)),
        stamina=np.array([p.get("stamina", 8000.0) for p in ps], np.float64),
        coll_ball=(fl & BIT_BALL) != 0,
        coll_player=(fl & BIT_PLAYER) != 0,
        coll_post=(fl & BIT_POST) != 0,
        tackle_cycles=((fl & (BIT_TACKLE | BIT_TACKLE_FAULT)) != 0).astype(np.int32),
        foul_charge_cycles=((fl & BIT_FOUL) != 0).astype(np.int32),
        cycle=np.int32(rec.get("cycle", 0)),
    )


def _build_worlds(arrs, layout):
    """One batched float64 World (leading axis = records) from per-record :func:`world_arrays`."""

    side, unum, goalie, _ = layout.arrays()
    N = len(arrs)
    w = ph.new_world(layout.num_players, side=side, unum=unum, goalie=goalie, dtype=jnp.float64)
    w = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (N,) + x.shape), w)
    stacked = {k: jnp.asarray(np.stack([a[k] for a in arrs])) for k in arrs[0]}
    return w.replace(**stacked)


def first_of_trial(recs) -> List[bool]:
    """Per record: the first observation of a trial (first record of its episode, and the run's
    first cycle or a reset frame with every recorded velocity exactly 0)."""
    out = []
    seen = set()
    for r in recs:
        ep = r.get("episode")
        first = ep not in seen
        seen.add(ep)
        still = r["ball"]["vx"] == 0 and r["ball"]["vy"] == 0 and all(p["vx"] == 0 and p["vy"] == 0 for p in r["players"])
        out.append(bool(first and (int(r.get("cycle", 0)) <= 1 or still)))
    return out


# ------------------------------------------------------------------------------ computing

_FNS = {}


def _feature_fn(feature_set, layout):
    """A jitted, vmapped features function of a batch of worlds (cached per set and layout)."""

    key = (feature_set, layout)
    if key not in _FNS:
        slot = layout.agent_slots[0]
        if feature_set == "high_level":
            one = lambda w: F.high_level(w, layout, slot, True)
        elif feature_set == "low_level":
            one = lambda w: F.low_level(w, layout, slot, True, faithful_defense=True)
        else:
            raise ValueError(f"feature_set = {feature_set!r}; expected 'high_level' or 'low_level'")

        def batch(ws):
            f = jax.vmap(one)(ws)
            tm, op = jax.vmap(lambda w: F.player_order(w, layout, slot, feature_set=feature_set, faithful_defense=True))(ws)
            return f, tm, op

        _FNS[key] = jax.jit(batch)
    return _FNS[key]


def compute(recs, feature_set):
    """Features (N, n) float64 and, per record, the tolerance vector (inf = skipped) for the records
    ``recs`` (all with one player set), computed in float64."""

    with x64():
        layout = layout_of(recs[0])
        arrs = [world_arrays(r) for r in recs]
        f, tm, op = _feature_fn(feature_set, layout)(_build_worlds(arrs, layout))
        f, tm, op = np.asarray(f, np.float64), np.asarray(tm), np.asarray(op)
    n = f.shape[1]
    tol = np.full(f.shape, TOL)
    if feature_set == "low_level":
        slot = layout.agent_slots[0]
        T, O = tm.shape[1], op.shape[1]

        def widen(i, idx, speed):
            if speed < VEL_SKIP:
                tol[i, list(idx)] = np.inf
            else:
                tol[i, list(idx)] = TOL + VEL_ROUNDING / speed

        for i, a in enumerate(arrs):
            speeds = np.hypot(a["vel"][:, 0], a["vel"][:, 1])
            widen(i, F.SELF_VEL_DIR, speeds[slot])
            widen(i, F.BALL_VEL_DIR, float(np.hypot(*a["ball_vel"])))
            for k in range(T + O):
                who = int(tm[i, k] if k < T else op[i, k - T])  # slot in block k, -1 = missing
                if who >= 0:
                    base = F.LOW_LEVEL_BASE + F.PLAYER_BLOCK * k
                    widen(i, (base + F.BLOCK_VEL_DIR[0], base + F.BLOCK_VEL_DIR[1]), speeds[who])
    return f, tol, layout, n


def last_action_index(feature_set, n):
    return n - 2 if feature_set == "high_level" else n - 1


# -------------------------------------------------------------------------------- judging


def judge_file(path) -> dict:
    """Compare every record of one feature file; returns a JSON-serialisable report dict."""
    recs = load_records(path)
    name = os.path.basename(path)
    if not recs:
        return {"file": name, "path": path, "records": 0, "passed": False, "error": "no records"}
    sets = {r["feature_set"] for r in recs}
    if len(sets) != 1:
        raise ValueError(f"{name}: mixed feature sets {sorted(sets)}")
    fs = sets.pop()
    # group records by their player set (one compiled function per layout)
    groups: Dict[tuple, List[int]] = {}
    for i, r in enumerate(recs):
        key = tuple((p["side"], int(p["unum"]), bool(p.get("goalie", False)), bool(p.get("is_agent"))) for p in _slots(r))
        groups.setdefault(key, []).append(i)
    N = len(recs)
    feats = [None] * N
    tols = [None] * N
    n = None
    for idx in groups.values():
        f, tol, _, n_g = compute([recs[i] for i in idx], fs)
        for k, i in enumerate(idx):
            feats[i], tols[i] = f[k], tol[k]
        n = n_g if n is None else n
        if n_g != n:
            raise ValueError(f"{name}: records with different feature counts ({n} and {n_g})")
    for r in recs:
        if len(r["features"]) != n:
            raise ValueError(
                f"{name}: episode {r.get('episode')} cycle {r.get('cycle')} has {len(r['features'])} features; the record's players give {n} for the {fs} set"
            )
    got = np.stack(feats)
    tol = np.stack(tols)
    want = np.array([r["features"] for r in recs], np.float64)
    la = last_action_index(fs, n)
    err = np.abs(got - want)
    compared = np.isfinite(tol)
    compared[:, la] = False
    bad = compared & (err > tol)
    first = np.array(first_of_trial(recs))
    frozen_bits = np.array([bool(_hex(next(p for p in r["players"] if p.get("is_agent"))) & (BIT_TACKLE | BIT_TACKLE_FAULT | BIT_FOUL)) for r in recs])
    ambiguous = np.zeros(N, bool)
    if fs == "low_level":
        only8 = bad[:, 8] & (bad.sum(1) == 1)
        ambiguous = only8 & frozen_bits & ~first
    counted = ~first & ~ambiguous
    ok_rec = ~bad.any(1)
    n_counted = int(counted.sum())
    n_match = int((ok_rec & counted).sum())
    share = n_match / n_counted if n_counted else 0.0
    # per-feature statistics over the counted records
    per_err = np.where(compared & counted[:, None], err, 0.0).max(0) if N else np.zeros(n)
    per_ratio = np.where(compared & counted[:, None], err / tol, 0.0).max(0)
    per_share = np.array([float(((~bad[:, j]) & counted).sum() / n_counted) if n_counted else 0.0 for j in range(n)])
    worst = int(np.argmax(per_ratio))
    failing = []
    for i in np.nonzero(bad.any(1))[0]:
        js = np.nonzero(bad[i])[0]
        failing.append(
            {
                "episode": recs[i].get("episode"),
                "cycle": recs[i].get("cycle"),
                "first_of_trial": bool(first[i]),
                "frozen_ambiguity": bool(ambiguous[i]),
                "features": [int(j) for j in js],
                "max_error": float(err[i, js].max()),
                "errors": {int(j): [float(got[i, j]), float(want[i, j])] for j in js},
            }
        )
    last_neg = [{"episode": r.get("episode"), "cycle": r.get("cycle"), "first_of_trial": bool(first[i])} for i, r in enumerate(recs) if r["features"][la] < 0]
    n_first = int(first.sum())
    return {
        "file": name,
        "path": path,
        "feature_set": fs,
        "num_features": int(n),
        "records": N,
        "counted": n_counted,
        "matching": n_match,
        "share": share,
        "share_all_records": float(ok_rec.sum() / N),
        "first_of_trial": n_first,
        "first_of_trial_matching": int((ok_rec & first).sum()),
        "frozen_ambiguity": int(ambiguous.sum()),
        "worst_feature": worst,
        "worst_error": float(per_err[worst]),
        "worst_tolerance_ratio": float(per_ratio[worst]),
        "per_feature_max_error": [float(x) for x in per_err],
        "per_feature_share": [float(x) for x in per_share],
        "last_action_index": int(la),
        "last_action_negative": last_neg,
        "failing": failing,
        "passed": bool(n_counted > 0 and share >= PASS_SHARE),
    }


def run(files, verbose: bool = False) -> Tuple[bool, List[dict]]:
    """Judge every feature file, print a table, and return (all passed, per-file reports)."""
    reports = []
    print(f"\nFeature cases (tolerance {TOL:g}, velocity directions + {VEL_ROUNDING:g}/|v|; PASS at >= {PASS_SHARE:.0%} of records; float64)")
    print(f"{'file':40s} {'set':10s} {'records':>7s} {'counted':>7s} {'match':>7s} {'share':>7s} {'1st-of-trial':>12s} {'worst feature (err)':>24s} | result")
    ok = True
    for path in files:
        try:
            r = judge_file(path)
        except Exception as e:  # a broken file must not hide the others
            ok = False
            print(f"{os.path.basename(path):40s} ERROR {type(e).__name__}: {e}")
            reports.append({"file": os.path.basename(path), "path": path, "error": f"{type(e).__name__}: {e}", "passed": False})
            continue
        reports.append(r)
        ok &= r["passed"]
        if r["records"] == 0:
            print(f"{r['file']:40s} ERROR no records")
            continue
        worst = f"#{r['worst_feature']} {r['worst_error']:.1e} ({r['worst_tolerance_ratio']:.2f} tol)"
        print(
            f"{r['file']:40s} {r['feature_set']:10s} {r['records']:7d} {r['counted']:7d} {r['matching']:7d} {r['share']:7.1%} "
            f"{r['first_of_trial_matching']:>5d}/{r['first_of_trial']:<6d} {worst:>24s} | {'PASS' if r['passed'] else 'FAIL'}"
            + (f" [{r['frozen_ambiguity']} frozen-ambiguity record(s) left out]" if r["frozen_ambiguity"] else "")
        )
        if r["last_action_negative"]:
            items = ", ".join(f"{d['episode']}/{d['cycle']}" + ("*" if d["first_of_trial"] else "") for d in r["last_action_negative"])
            print(f"    last-action -1 (not compared; * = first of trial) at episode/cycle: {items}")
        if verbose or not r["passed"]:
            for fr in r["failing"]:
                tag = " (first of trial)" if fr["first_of_trial"] else (" (frozen ambiguity)" if fr["frozen_ambiguity"] else "")
                pairs = ", ".join(f"#{j}: {g:+.4f} vs {w:+.4f}" for j, (g, w) in list(fr["errors"].items())[:6])
                more = "" if len(fr["errors"]) <= 6 else f", ... ({len(fr['errors'])} entries)"
                print(f"    failing episode {fr['episode']} cycle {fr['cycle']}{tag}: {pairs}{more} (jaxsoccer vs HFO)")
    return ok, reports


def collect(paths):
    """``.jsonl`` files of the given files / folders (folders: ``*.jsonl`` and ``features/*.jsonl``)."""
    out = []
    for p in paths:
        if os.path.isdir(p):
            out += glob.glob(os.path.join(p, "*.jsonl")) + glob.glob(os.path.join(p, "features", "*.jsonl"))
        elif os.path.exists(p):
            out.append(p)
        else:
            raise FileNotFoundError(f"no such file or folder: {p!r}")
    return sorted(set(out))


def main(argv=None):
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m jaxsoccer.conformance.features", description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", help="feature .jsonl files or folders of them")
    ap.add_argument("--verbose", action="store_true", help="list every failing record")
    ap.add_argument("--json", dest="json_out", help="also write the report as JSON")
    a = ap.parse_args(argv)
    if a.json_out is not None and not json_target_ok(a.json_out):
        return 2
    files = collect(a.paths)
    if not files:
        print("error: no feature files found", file=sys.stderr)
        return 2
    ok, rep = run(files, verbose=a.verbose)
    print("RESULT: " + ("PASS" if ok else "FAIL"))
    if a.json_out and not write_json_report(a.json_out, rep):
        return 2
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
