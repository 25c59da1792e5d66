"""Atomic checkpoints of pytrees with ``flax.serialization`` (msgpack).

Writes go to a temporary file in the target folder, are flushed to disk, then renamed over the
target with ``os.replace`` (atomic on POSIX), so a crash never leaves a half-written file. Typed
PRNG keys (``jax.random.key``) are stored as their raw key data and rebuilt on load from the
template's key type; raw ``uint32`` keys need nothing special.
"""

from __future__ import annotations

from typing import Any

import jax
import numpy as np
from flax import serialization

from jaxsoccer.util.files import atomic_write_bytes, atomic_write_text  # noqa: F401  (checkpoint.atomic_write_*)


def _is_typed_key(x) -> bool:
    return isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def _to_host(tree):
    def conv(x):
        if _is_typed_key(x):
            x = jax.random.key_data(x)
        return np.asarray(x) if isinstance(x, (jax.Array, np.ndarray)) or np.isscalar(x) else x

    return jax.tree_util.tree_map(conv, tree)


def to_bytes(tree: Any) -> bytes:
    return serialization.to_bytes(_to_host(tree))


def from_bytes(template: Any, data: bytes) -> Any:
    """Restore bytes written by :func:`to_bytes` into the structure (and key types) of ``template``."""
    restored = serialization.from_bytes(_to_host(template), data)

    def back(t, r):
        if _is_typed_key(t):
            return jax.random.wrap_key_data(r, impl=jax.random.key_impl(t))
        return r

    return jax.tree_util.tree_map(back, template, restored)


def save(path: str, tree: Any) -> None:
    """Atomically write ``tree`` (any pytree of arrays and Python scalars) to ``path``."""
    atomic_write_bytes(path, to_bytes(tree))


def load(path: str, template: Any) -> Any:
    """Read ``path`` into the structure of ``template``; a clear ``ValueError`` if it does not fit."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as e:
        raise ValueError(f"cannot read checkpoint {path}: {e}") from None
    try:
        return from_bytes(template, data)
    except Exception as e:  # flax raises several types on a structure mismatch
        raise ValueError(f"checkpoint {path} does not match the expected structure (was it written by a different config?): {e}") from None
