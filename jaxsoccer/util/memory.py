"""The machine's memory, for refusing up front a request that cannot fit (instead of failing with
RESOURCE_EXHAUSTED after minutes of compiling)."""

from __future__ import annotations

import os

MEMORY_SHARE = 0.8  # the share of physical memory a run's state may take (XLA needs the rest)


def machine_memory_bytes() -> int:
    """Physical memory in bytes (0 where the platform does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 0


def tree_bytes(tree) -> int:
    """Bytes of the arrays (or ``jax.ShapeDtypeStruct``s) of a pytree."""
    import jax
    import numpy as np

    return sum(int(np.prod(np.shape(x))) * np.dtype(x.dtype).itemsize for x in jax.tree.leaves(tree))
