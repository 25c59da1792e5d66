"""XLA compile options shared by every jitted entry point (training loop, adapters, examples)."""

from __future__ import annotations

import os
from typing import Any, Dict

OPT_LEVEL_ENV = "JAXSOCCER_XLA_OPT_LEVEL"


def compiler_options() -> Dict[str, Any]:
    """XLA options for jitted functions. ``JAXSOCCER_XLA_OPT_LEVEL=1`` (read when a function is
    first jitted) lowers XLA's backend optimisation level: on CPU it cuts compile time of the
    training loop about 2.5x with no measurable run-time loss on the probe MDPs (the test suite
    uses it); unset = XLA's default."""
    v = os.environ.get(OPT_LEVEL_ENV, "").strip()
    if not v:
        return {}
    try:
        level = int(v)
    except ValueError:
        raise ValueError(f"{OPT_LEVEL_ENV}={v!r}: expected an integer optimisation level (0-3)") from None
    return {"xla_backend_optimization_level": level}
