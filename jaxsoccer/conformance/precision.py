"""The one float64 context of the conformance tools: replays and feature checks run in float64."""

from __future__ import annotations

import contextlib

import jax


@contextlib.contextmanager
def x64():
    """Enable float64 for the enclosed block (jax.enable_x64 or the older experimental one)."""
    if hasattr(jax, "enable_x64"):
        with jax.enable_x64(True):
            yield
    else:  # pragma: no cover - older jax (a lazy import: the module is gone from newer ones)
        from jax.experimental import enable_x64

        with enable_x64():
            yield
