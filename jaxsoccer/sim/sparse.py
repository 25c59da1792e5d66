"""``sparse_cond``: a conditional whose expensive branch, under ``vmap``, runs only for the batch
elements that take it.

Under ``jax.vmap`` a ``lax.cond`` on a batched predicate becomes a select: both branches run for
every element. The behaviour planners of HFO (shot evaluation, dribble search, pass evaluation)
matter only for the few games whose player on the ball chose them, so computing them for every
game of a batch of thousands wastes most of a step. ``sparse_cond(pred, fn, default_fn, x)``
behaves like ``lax.cond(pred, fn, default_fn, x)`` for one element; batched (through a custom
batching rule, ``jax.custom_batching.custom_vmap``) it gathers the elements with ``pred`` true,
runs ``fn`` on them in fixed-size chunks inside a ``lax.while_loop`` (as many chunks as needed, so
no element is ever dropped: the result equals the dense computation exactly) and scatters the
results back over ``default_fn``'s. The cost is proportional to the number of elements that take
the branch. Nested ``vmap`` (e.g. seeds x environments) works: the rule compacts the innermost
batch axis, and outer axes batch the loop.

Not reverse-mode differentiable through the branch (the environment's planners are not
differentiable anyway); pass ``dense=True`` (``EnvConfig.differentiable`` does) for the plain
``lax.cond``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax.custom_batching import custom_vmap

DEFAULT_CHUNK = 64


def _bcast(a, batched, B):
    return a if batched else jnp.broadcast_to(a, (B,) + jnp.shape(a))


def _take_rows(a, rows):
    """``a[rows[:, 0]]`` for in-bounds, non-negative (K, 1) ``rows``: one gather (jnp indexing
    would add a negative-index fix-up per array, which costs trace time over the many leaves)."""
    dims = jax.lax.GatherDimensionNumbers(offset_dims=tuple(range(1, a.ndim)), collapsed_slice_dims=(0,), start_index_map=(0,))
    return jax.lax.gather(a, rows, dims, (1,) + a.shape[1:], mode=jax.lax.GatherScatterMode.PROMISE_IN_BOUNDS)


def _put_rows(o, rows, y):
    """``o.at[rows[:, 0]].set(y, mode="drop")`` for non-negative (K, 1) ``rows`` (out-of-range
    rows are dropped)."""
    dims = jax.lax.ScatterDimensionNumbers(update_window_dims=tuple(range(1, o.ndim)), inserted_window_dims=(0,), scatter_dims_to_operand_dims=(0,))
    return jax.lax.scatter(o, rows, y.astype(o.dtype), dims, mode=jax.lax.GatherScatterMode.FILL_OR_DROP)


def sparse_cond(pred, fn, default_fn, x, *, chunk: int = None, dense: bool = False):
    """``fn(x) if pred else default_fn(x)``, computing ``fn`` only where ``pred`` under ``vmap``.

    ``fn`` and ``default_fn`` must return pytrees of the same structure, shapes and dtypes.
    ``chunk`` (static) is the number of elements processed per loop iteration (default
    ``DEFAULT_CHUNK``, read when the function is traced).
    """
    chunk = DEFAULT_CHUNK if chunk is None else chunk
    if dense:
        return jax.lax.cond(pred, fn, default_fn, x)
    # custom_vmap traces the unbatched primal and the batching rule apart; one jitted ``fn``
    # serves both, so the branch's Python runs once per trace (its jaxpr is cached by shapes)
    fn = jax.jit(fn, inline=True)

    @custom_vmap
    def f(pred, x):
        return jax.lax.cond(pred, fn, default_fn, x)

    @f.def_vmap
    def rule(axis_size, in_batched, pred, x):
        pb, xb = in_batched
        B = axis_size
        pred = _bcast(pred, pb, B)
        x = jax.tree.map(lambda a, b: _bcast(a, b, B), x, xb)
        out = jax.vmap(default_fn)(x)
        K = max(1, min(int(chunk), B))
        count = jnp.sum(pred.astype(jnp.int32))
        idx = jnp.nonzero(pred, size=B, fill_value=B)[0].astype(jnp.int32)
        idx = jnp.concatenate([idx, jnp.full((K,), B, jnp.int32)])

        def cond(c):
            return c[0] * K < count

        def body(c):
            j, out = c
            sl = jax.lax.dynamic_slice(idx, (j * K,), (K,))
            rows = jnp.minimum(sl, B - 1)[:, None]  # in bounds; the padding B is dropped on the way back
            xs = jax.tree.map(lambda a: _take_rows(a, rows), x)
            ys = jax.vmap(fn)(xs)
            out = jax.tree.map(lambda o, y: _put_rows(o, sl[:, None], y), out, ys)
            return j + 1, out

        _, out = jax.lax.while_loop(cond, body, (jnp.asarray(0, jnp.int32), out))
        return out, jax.tree.map(lambda _: True, out)

    return f(pred, x)
