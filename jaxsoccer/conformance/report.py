"""The conformance reports as JSON files (``--json`` of both conformance commands)."""

from __future__ import annotations

import json
import os
import sys

import numpy as np

from jaxsoccer.util.files import atomic_write_text


def _jsonable(x):
    """numpy scalars and arrays in a report (a failing case's ``passed`` is a numpy bool)."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def json_target_ok(path: str) -> bool:
    """Check ``--json PATH`` before any work: a file name (not a folder, not empty); says why not."""
    if path == "" or os.path.isdir(path):
        print(f"error: --json {path!r} must name a file to write, not a folder", file=sys.stderr)
        return False
    return True


def write_json_report(path: str, report) -> bool:
    """Write ``report`` atomically (missing folders are created); False, with a message, if it cannot."""
    try:
        atomic_write_text(path, json.dumps(report, indent=1, default=_jsonable) + "\n")
    except OSError as e:
        print(f"error: cannot write --json {path!r}: {e.strerror or e}", file=sys.stderr)
        return False
    return True
