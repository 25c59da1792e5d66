"""Jitted functions that compile once per argument signature and raise on a silent re-trace,
optionally with their batch split over the local devices (the training loop's programs)."""

from __future__ import annotations

import itertools
import threading
from typing import Any, Callable, Dict, Optional

import chex
import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding
from jax.sharding import PartitionSpec as PS

from jaxsoccer.util import parallel, trace_cache


class Compiled:
    """``jax.jit`` per argument signature (shapes, dtypes, weak types, tree structure), each
    wrapped in ``chex.assert_max_traces(n=1)``: a silent re-trace (and so re-compilation) of a
    signature already compiled raises instead of costing minutes.

    ``sharded = (env_build, axes, envs)`` splits the batch over the local devices, the axis chosen
    per signature (:func:`jaxsoccer.util.parallel.choose_batch_axis`): seeds or grid points with
    ``shard_map`` over the vmapped function (``axes``: leading batch axes of each argument), or the
    env axis of every env step (``env_build(mesh)``: the function with its env steps split).

    ``cache_key`` (a string naming the function and every static value it depends on) keeps the
    traced programs on disk where the trace cache is on (:mod:`jaxsoccer.util.trace_cache`), so a
    second process skips the tracing; None traces in every process."""

    _instances = itertools.count()  # names stable from run to run (the compilation cache keys on them)

    def __init__(self, fn, donate=(), options=None, label="fn", sharded=None, cache_key=None):
        self._fn, self._donate, self._options, self._label = fn, donate, options or None, label
        self._cache_key = cache_key
        self._seq = next(Compiled._instances)
        self._sharded = sharded
        self._by_sig: Dict[Any, Callable] = {}
        self._placement: Dict[Any, Any] = {}  # signature -> (batch axis, argument shardings) when split
        self._ahead: Dict[Any, Callable] = {}  # signature -> executable compiled by compile_ahead
        self._lock = threading.RLock()

    @staticmethod
    def _signature(args):
        leaves, tree = jax.tree_util.tree_flatten(args)
        return tree, tuple((tuple(jnp.shape(x)), str(jnp.result_type(x)), bool(getattr(x, "weak_type", False))) for x in leaves)

    def _plan(self, args):
        """``(function, (argument shardings, output sharding) or None, batch axis or None)``."""
        if self._sharded is None:
            return self._fn, None, None
        env_build, axes, envs = self._sharded
        lead = jnp.shape(jax.tree_util.tree_leaves(args[0])[0])
        mesh = parallel.local_mesh()
        axis = parallel.choose_batch_axis(lead[0], lead[1], envs, mesh.devices.size)
        if axis is None:
            return self._fn, None, None
        if axis == "envs":
            rep = NamedSharding(mesh, PS())  # the learner and the replay run replicated
            return env_build(mesh), (tuple(rep for _ in args), rep), axis
        split = {"seeds": {2: PS(None, parallel.AXIS)}, "points": {2: PS(parallel.AXIS), 1: PS(parallel.AXIS)}}[axis]
        in_specs = tuple(split.get(n, PS()) for n in axes)
        fn = parallel.shard_map_fn(self._fn, mesh, in_specs, split[2])
        return fn, (tuple(NamedSharding(mesh, p) for p in in_specs), NamedSharding(mesh, split[2])), axis

    def _jitted(self, sig, args):
        f = self._by_sig.get(sig)
        if f is None:
            inner, shardings, axis = self._plan(args)

            def body(*a):
                return inner(*a)

            body.__name__ = f"{self._label}_{self._seq}_{len(self._by_sig)}"
            kw = {} if shardings is None else dict(in_shardings=shardings[0], out_shardings=shardings[1])
            kw.update(donate_argnums=self._donate, compiler_options=self._options)
            traced = chex.assert_max_traces(body, n=1)
            if self._cache_key is None:
                f = jax.jit(traced, **kw)
            else:
                f = trace_cache.jit(traced, args, key=f"{self._cache_key}|{self._label}|{len(self._by_sig)}", **kw)
            self._by_sig[sig] = f
            if shardings is not None:
                self._placement[sig] = (axis, shardings[0])
        return f

    def __call__(self, *args):
        sig = self._signature(args)
        with self._lock:  # one trace per signature, also when another thread is compiling it ahead
            f = self._ahead.get(sig) or self._jitted(sig, args)
        placed = self._placement.get(sig)
        if placed is not None:  # place the arguments on the mesh (no copy when already there)
            args = jax.device_put(args, placed[1])
        return f(*args)

    def compile_ahead(self, *args) -> None:
        """Trace, lower and compile the program for this argument signature now (``args`` may
        have ``ShapeDtypeStruct`` leaves), so that a later call with arrays of that signature runs
        at once; meant for a background thread while other programs run (the evaluation is
        compiled while the training loop runs). A signature already compiled is left alone."""
        sig = self._signature(args)
        with self._lock:
            if sig in self._ahead or (sig in self._by_sig and self._by_sig[sig]._cache_size()):
                return
            self._ahead[sig] = self._jitted(sig, args).lower(*args).compile()

    def batch_axis(self, *args) -> Optional[str]:
        """The axis split over devices for this argument signature (after a call): ``"seeds"``,
        ``"points"``, ``"envs"`` or ``None``."""
        placed = self._placement.get(self._signature(args))
        return None if placed is None else placed[0]

    def compiled_text(self, *args) -> str:
        """The optimised HLO of the program already compiled for this argument signature (shapes
        suffice: ``ShapeDtypeStruct`` leaves work), for inspecting what XLA made of the loop."""
        sig = self._signature(args)
        if sig in self._ahead:
            return self._ahead[sig].as_text()
        f = self._by_sig.get(sig)
        if f is None:
            raise ValueError("compiled_text: call the function once with arguments of this signature first")
        return f.lower(*args).compile().as_text()

    def compiled_count(self) -> int:
        """How many signatures were compiled (each exactly once)."""
        return sum(f._cache_size() for f in self._by_sig.values()) + len(self._ahead)
