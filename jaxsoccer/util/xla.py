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


YNN_DOT_ONLY = {"xla_cpu_experimental_ynn_fusion_type": "LIBRARY_FUSION_TYPE_DOT"}
_ynn_ok = None


def dot_only_library_fusions() -> Dict[str, Any]:
    """Compile options that keep XLA:CPU's YNNPACK library fusions to dot products (no reduce or
    elementwise fusions), or ``{}`` where they do not apply (another backend, or an XLA without
    the option). Measured (2-core CPU, jax 0.10.2): the gradient of a LayerNorm MLP (2 x 64, batch
    4096) under the training loop's ``vmap`` over (grid point, seed) takes 11.95 ms with the
    default fusions, 2.34 ms with dot-only ones (2 x 128: 16.27 -> 5.20 ms), because the
    LayerNorm parameters' batch reductions run as slow YNNPACK reduce fusions; the env step is
    unchanged within noise. The training loop uses it for networks with LayerNorm (PQN)."""
    global _ynn_ok
    import jax

    if jax.default_backend() != "cpu":
        return {}
    if _ynn_ok is None:
        try:
            jax.jit(lambda x: x + 1, compiler_options=YNN_DOT_ONLY).lower(1.0).compile()
            _ynn_ok = True
        except Exception:  # an XLA that does not know the option
            _ynn_ok = False
    return dict(YNN_DOT_ONLY) if _ynn_ok else {}
