"""Which code produced a result: the package version and, in a git checkout, the commit."""

from __future__ import annotations

import functools
import importlib.metadata
import os
import subprocess
from typing import Dict, Optional

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@functools.lru_cache(maxsize=1)
def git_commit() -> Optional[str]:
    """The commit of the checkout the package runs from, with ``+dirty`` when tracked files
    differ from it; None outside a git checkout (an installed wheel) or without git."""
    root = os.path.dirname(PACKAGE_DIR)
    try:
        run = lambda *a: subprocess.run(["git", "-C", root, *a], capture_output=True, text=True, timeout=10)
        head = run("rev-parse", "HEAD")
        if head.returncode != 0:
            return None
        dirty = run("status", "--porcelain", "--untracked-files=no", "--", PACKAGE_DIR)
        return head.stdout.strip() + ("+dirty" if dirty.returncode == 0 and dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def code_version() -> Dict[str, Optional[str]]:
    """``{"jaxsoccer_version", "git_commit"}`` for a results file."""
    try:
        version = importlib.metadata.version("jaxsoccer")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree that is not installed
        version = None
    return {"jaxsoccer_version": version, "git_commit": git_commit()}
