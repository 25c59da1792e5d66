"""The conformance command: ``python -m jaxsoccer.conformance FILE_OR_DIR ... [--json OUT] [--verbose]``.

Trajectory cases (``*.json``) are judged by :mod:`jaxsoccer.conformance.trajectories`, feature cases
(``*.jsonl``, also in a ``features/`` subfolder) by :mod:`jaxsoccer.conformance.features`.
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import os
import sys

from jaxsoccer.conformance import features as feature_conformance
from jaxsoccer.conformance.report import json_target_ok, write_json_report
from jaxsoccer.conformance.trajectories import ANG_TOL, POS_TOL, VEL_TOL, judge_trajectory

# ---------------------------------------------------------------------------------- the CLI


def collect(paths):
    """Expand files and folders into (trajectory json files, feature jsonl files)."""
    traj, feats = [], []
    for p in paths:
        if os.path.isdir(p):
            traj += sorted(glob.glob(os.path.join(p, "*.json")))
            feats += sorted(glob.glob(os.path.join(p, "*.jsonl")))
            feats += sorted(glob.glob(os.path.join(p, "features", "*.jsonl")))
        elif p.endswith(".jsonl"):
            feats.append(p)
        elif p.endswith(".json"):
            if p.endswith(".meta.json"):
                continue
            traj.append(p)
        elif not os.path.exists(p):
            raise FileNotFoundError(f"no such file or folder: {p!r}")
        else:
            raise ValueError(f"{p!r} is neither a .json trajectory case, a .jsonl feature file nor a folder")
    traj = [t for t in traj if not t.endswith(".meta.json")]
    return sorted(set(traj)), sorted(set(feats))


def _fmt(x):
    return f"{x:.2e}"


def main(argv=None):
    ap = argparse.ArgumentParser(
        allow_abbrev=False,
        prog="python -m jaxsoccer.conformance",
        description="Replay the cases recorded from the real HFO server and report how far jaxsoccer is from them.",
    )
    ap.add_argument("paths", nargs="+", help="trajectory .json files, feature .jsonl files or folders of them")
    ap.add_argument("--json", dest="json_out", help="also write the full report as JSON to this file")
    ap.add_argument("--verbose", action="store_true", help="list every failing feature record")
    a = ap.parse_args(argv)
    if a.json_out is not None and not json_target_ok(a.json_out):
        return 2
    try:
        traj, feats = collect(a.paths)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if not traj and not feats:
        print("error: no conformance cases found in " + ", ".join(a.paths), file=sys.stderr)
        return 2
    ok = True
    report = {"trajectories": [], "features": []}
    if traj:
        print(f"Trajectory cases (one-step tolerance {POS_TOL:g} m, {VEL_TOL:g} m/cycle, {ANG_TOL:g} deg; float64)")
        hdr = f"{'case':34s} {'steps':>5s} {'pos':>9s} {'vel':>9s} {'ang':>9s} | {'free pos':>9s} {'refined':>9s} {'free vel':>9s} {'free ang':>9s} | result"
        print(hdr)
        for path in traj:
            try:
                r = judge_trajectory(path)
            except Exception as e:  # a broken case must not hide the others
                ok = False
                print(f"{os.path.basename(path):34s} ERROR {type(e).__name__}: {e}")
                report["trajectories"].append({"case": os.path.basename(path), "error": str(e)})
                continue
            ok &= r.passed
            free_note = "" if min(r.free_pos, r.refined_free_pos) <= r.free_expect else f" (free run above the expected {r.free_expect:g} m)"
            print(
                f"{r.case:34s} {r.steps:5d} {_fmt(r.one_step_pos)} {_fmt(r.one_step_vel)} {_fmt(r.one_step_ang)} | "
                f"{_fmt(r.free_pos)} {_fmt(r.refined_free_pos)} {_fmt(r.free_vel)} {_fmt(r.free_ang)} | "
                f"{'PASS' if r.passed else 'FAIL'}{free_note}"
                + (f" [skipped {r.skipped_steps} reset step(s)]" if r.skipped_steps else "")
                + (f" [{r.excluded_players} player-step(s) with unknown commands left out]" if r.excluded_players else "")
            )
            report["trajectories"].append(dataclasses.asdict(r))
    if feats:
        fok, frep = feature_conformance.run(feats, verbose=a.verbose)
        ok &= fok
        report["features"] = frep
    n_t = len(report["trajectories"])
    n_pass = sum(1 for r in report["trajectories"] if r.get("passed"))
    print(f"\nSummary: {n_pass}/{n_t} trajectory case(s) PASS" + ("" if not feats else f"; {len(feats)} feature file(s) checked"))
    print("RESULT: " + ("PASS" if ok else "FAIL"))
    if a.json_out:
        if not write_json_report(a.json_out, report):
            return 2
    return 0 if ok else 1
