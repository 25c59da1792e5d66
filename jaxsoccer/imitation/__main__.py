"""``python -m jaxsoccer.imitation --config configs/imitation_3v3.yaml [--out DIR] [--force]``:
seed 000's study (``jaxsoccer.imitation.study``); ``--results`` also stores the tables where the
README quotes them (``benchmarks/results/imitation.*``)."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from typing import List, Optional

from jaxsoccer.imitation.study import load_study, run_study, write_outputs
from jaxsoccer.util import compile_cache


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m jaxsoccer.imitation", description="Seed 000: record, train, deploy and evaluate imitation of the scripted defence.", allow_abbrev=False
    )
    p.add_argument("--config", required=True, help="a study config (configs/imitation_*.yaml)")
    p.add_argument("--out", default=None, help="study folder (default runs/<study name>)")
    p.add_argument("--force", action="store_true", help="redo every stage instead of reusing complete ones")
    p.add_argument("--results", default=None, help="also copy imitation.json / .md / .png into this folder (e.g. benchmarks/results)")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        study = load_study(a.config)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    compile_cache.enable()
    out = a.out or os.path.join("runs", study.get("name", "imitation"))
    rep = run_study(study, out, force=a.force)
    paths = write_outputs(rep, out)
    if a.results:
        os.makedirs(a.results, exist_ok=True)
        for p in paths:
            shutil.copyfile(p, os.path.join(a.results, os.path.basename(p)))
    print("\n".join(paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
