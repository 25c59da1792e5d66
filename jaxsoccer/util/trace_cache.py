"""Traced programs kept on disk, so that a second process skips the tracing too.

JAX's persistent compilation cache (:mod:`jaxsoccer.util.compile_cache`) turns a second
process's XLA compile into a load, but not the tracing of the Python into a program that comes
before it: on a 2-core CPU 6.5-9 s for a 1v0 or 1v1 env step and 15-18 s for 2v2 to 4v5
(``benchmarks/results/compile_time.json``), every time a command starts. This cache stores the traced and lowered program (``jax.export``'s serialised
StableHLO and the output's tree structure) under a key of everything the tracing depends on; a
later process with the same key deserialises it (milliseconds), and the compile of the
deserialised program is the compilation cache's load. The program run is the same one either
way: a first process also runs the exported program, so the two compile the same module and
give bit-identical results.

The key (sha256) covers:

* the caller's ``key``, which must name the function and every static value it closes over
  (e.g. a training config's static part, :func:`jaxsoccer.algos.hparams.static_key`) and must not
  hold memory addresses (a key with ``" at 0x"`` in it is refused);
* the arguments' tree structure, shapes, dtypes and weak types, and the jit options;
* the source of every module of the ``jaxsoccer`` package (any edit invalidates every entry),
  of the file defining ``fn``, and of every file registered with :func:`depends_on` (the
  modules of registered scenarios and hooks and of ``--import``; while something without a
  source file is registered, e.g. a hook defined in a notebook, the cache stands aside), the
  JAX / jaxlib versions, the backend and its devices, the JAX settings that change tracing
  (x64, matmul precision, PRNG implementation, ...), and every ``JAXSOCCER_*`` environment
  variable.

It is on where the compilation cache is on (the command-line tools; research code calls
:func:`jaxsoccer.util.compile_cache.enable`), in ``<compilation cache>/jaxsoccer-traces``;
``JAXSOCCER_TRACE_CACHE=0`` (or ``off`` / ``false`` / ``no``) turns this part off alone. A program
that cannot be exported (one with a host callback) is traced and jitted as usual, and a marker
file remembers that so later processes do not try again. An entry that cannot be read is
ignored and rewritten. Entries are written to a temporary file and renamed into place, so a
process killed half-way leaves no half-written entry. Entries are pickles, read as trusted,
like the executables in JAX's own cache: keep the folder one only you can write to.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import tempfile
from typing import Any, Callable, Optional

import jax

SWITCH_ENV = "JAXSOCCER_TRACE_CACHE"
SUBDIR = "jaxsoccer-traces"
_OFF = {"0", "off", "false", "no"}
# JAX settings that change what a function traces to
_CONFIG_NAMES = (
    "jax_enable_x64",
    "jax_default_matmul_precision",
    "jax_numpy_rank_promotion",
    "jax_numpy_dtype_promotion",
    "jax_default_prng_impl",
    "jax_threefry_partitionable",
    "jax_enable_checks",
    "jax_debug_nans",
    "jax_debug_infs",
    "jax_disable_jit",
)
# environment variables that only say where caches are or switch them
_ENV_IGNORED = {SWITCH_ENV, "JAXSOCCER_CACHE_DIR", "JAXSOCCER_COMPILATION_CACHE"}

# words of jax.export's errors for what a serialised program cannot hold (host callbacks are
# custom calls without a compatibility guarantee; effects; unserialisable types)
_NOT_EXPORTABLE = ("custom call", "callback", "effect", "serializ", "export")

_state = {"dir": None, "fingerprint": None, "untracked": None}
_SOURCES: set = set()  # files the traced programs depend on besides the package


def enable(path: str) -> Optional[str]:
    """Keep traced programs under ``path`` (unless ``JAXSOCCER_TRACE_CACHE`` says off). Returns
    the directory in use, or None when off (also when it cannot be created)."""
    if os.environ.get(SWITCH_ENV, "").strip().lower() in _OFF:
        _state["dir"] = None
        return None
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        print(f"jaxsoccer: trace cache off ({path}: {e.strerror})", file=sys.stderr)
        _state["dir"] = None
        return None
    _state["dir"] = path
    return path


def disable() -> None:
    """Stop using the trace cache in this process (entries on disk are kept)."""
    _state["dir"] = None


def directory() -> Optional[str]:
    """The directory in use, or None when the trace cache is off."""
    return _state["dir"]


def package_fingerprint() -> str:
    """sha256 of the source of every module of the ``jaxsoccer`` package (computed once)."""
    if _state["fingerprint"] is None:
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        h = hashlib.sha256()
        for base, dirs, files in os.walk(root):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(f for f in files if f.endswith(".py")):
                p = os.path.join(base, name)
                h.update(os.path.relpath(p, root).encode())
                with open(p, "rb") as f:
                    h.update(hashlib.sha256(f.read()).digest())
        _state["fingerprint"] = h.hexdigest()
    return _state["fingerprint"]


def _source_file(obj) -> Optional[str]:
    import inspect

    if isinstance(obj, str):
        return os.path.abspath(obj) if os.path.isfile(obj) else None
    obj = inspect.unwrap(getattr(obj, "func", obj)) if callable(obj) else obj  # functools.partial, decorators
    try:
        path = inspect.getsourcefile(obj) or inspect.getsourcefile(inspect.getmodule(obj))
    except TypeError:
        path = None
    return os.path.abspath(path) if path and os.path.isfile(path) else None


def depends_on(obj) -> None:
    """Make every key depend on the source file of ``obj`` (a function, class, module or path),
    e.g. a registered reward hook's module, so that editing it invalidates the stored programs.
    Something without a source file (defined in a notebook or with ``exec``) turns the cache off
    for this process, since its edits could not be seen."""
    path = _source_file(obj)
    if path is None:
        _state["untracked"] = getattr(obj, "__qualname__", None) or repr(obj)[:80]
    else:
        _SOURCES.add(path)


def _sources(fn) -> tuple:
    files = set(_SOURCES)
    own = _source_file(fn)
    if own is not None:
        files.add(own)
    out = []
    for p in sorted(files):
        try:
            with open(p, "rb") as f:
                out.append((p, hashlib.sha256(f.read()).hexdigest()))
        except OSError:
            out.append((p, "unreadable"))
    return tuple(out)


def _environment() -> str:
    import jaxlib

    devices = jax.devices()
    config = tuple((n, repr(getattr(jax.config, n, None))) for n in _CONFIG_NAMES)
    env = tuple(sorted((k, v) for k, v in os.environ.items() if k.startswith("JAXSOCCER_") and k not in _ENV_IGNORED))
    return repr((jax.__version__, jaxlib.__version__, jax.default_backend(), len(devices), devices[0].device_kind, config, env))


_SCALAR_AVALS: dict = {}  # (Python scalar type, x64) -> aval; jnp's type inference is slow per call


def _aval(x) -> tuple:
    if hasattr(x, "shape") and hasattr(x, "dtype"):  # arrays, ShapeDtypeStruct, tracers: attributes are fast
        weak = getattr(x, "weak_type", None)
        return (tuple(x.shape), str(x.dtype), bool(getattr(getattr(x, "aval", None), "weak_type", False) if weak is None else weak))
    k = (type(x), bool(jax.config.jax_enable_x64))
    if k not in _SCALAR_AVALS:
        _SCALAR_AVALS[k] = (tuple(jax.numpy.shape(x)), str(jax.numpy.result_type(x)), False)
    return _SCALAR_AVALS[k]


def entry_key(key: str, args, options: Any = None, fn: Callable = None) -> str:
    """The cache key (hex) of ``key``'s program (function ``fn``) for these arguments and jit
    options."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    parts = (key, str(tree), tuple(_aval(x) for x in leaves), repr(options), package_fingerprint(), _sources(fn), _environment())
    return hashlib.sha256(repr(parts).encode()).hexdigest()


def _write(path: str, payload: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix=".tmp-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def _read(path: str):
    """``(exported, out_tree)``, ``"plain"`` for a not-exportable marker, or None (absent or
    unreadable)."""
    from jax import export

    try:
        with open(path, "rb") as f:
            payload = f.read()
    except OSError:
        return None
    try:
        kind, blob, out_tree = pickle.loads(payload)
        if kind == "plain":
            return "plain"
        return export.deserialize(bytearray(blob)), out_tree
    except Exception:  # a truncated or foreign file: ignored, then rewritten
        return None


def _program(fn: Callable, args, key: str, jit_kwargs: dict):
    """``(exported, out_tree)`` of ``fn`` for ``args``'s signature, read or traced and stored, or
    None where the program is to be jitted as usual (cache off, not exportable)."""
    folder = _state["dir"]
    if folder is None:
        return None
    if " at 0x" in key:
        raise ValueError(f"trace_cache: key {key[:200]!r} holds a memory address, which changes from process to process")
    if _state["untracked"]:
        if _state["untracked"] is not True:
            print(f"jaxsoccer: trace cache off: {_state['untracked']} has no source file whose edits it could follow", file=sys.stderr)
            _state["untracked"] = True
        return None
    path = os.path.join(folder, entry_key(key, args, sorted(jit_kwargs.items(), key=lambda kv: kv[0]), fn) + ".trace")
    found = _read(path)
    if found == "plain":
        return None
    return found if found is not None else _export(fn, args, jit_kwargs, path)


def _calling(exported, out_tree, name):
    def run(*a):
        return jax.tree_util.tree_unflatten(out_tree, exported.call(*jax.tree_util.tree_leaves(a)))

    run.__name__ = name
    return run


def jit(fn: Callable, args, *, key: str, **jit_kwargs) -> Callable:
    """A jitted ``fn`` for arguments of ``args``'s signature (arrays or ``ShapeDtypeStruct``
    leaves): with the cache on, the program is looked up under ``key`` (see the module docstring)
    and, when absent, traced, exported and stored; off, plain ``jax.jit(fn, **jit_kwargs)``.
    The result is a ``jax.jit`` object (``.lower``, ``.trace`` work) that takes and returns the
    same pytrees as ``fn``; call it with arguments of this signature only."""
    found = _program(fn, args, key, jit_kwargs)
    if found is None:
        return jax.jit(fn, **jit_kwargs)
    return jax.jit(_calling(*found, getattr(fn, "__name__", "program")), **jit_kwargs)


def _export(fn, args, jit_kwargs, path):
    from jax import export

    leaves, tree = jax.tree_util.tree_flatten(args)
    specs = [jax.ShapeDtypeStruct(shape, dtype, weak_type=weak) for shape, dtype, weak in map(_aval, leaves)]
    out_tree = []

    def flat(*lv):
        out = fn(*jax.tree_util.tree_unflatten(tree, lv))
        out_leaves, t = jax.tree_util.tree_flatten(out)
        out_tree.append(t)
        return out_leaves

    flat.__name__ = getattr(fn, "__name__", "program")
    shard = {k: v for k, v in jit_kwargs.items() if k in ("in_shardings", "out_shardings")}
    if "in_shardings" in shard:  # per argument -> per leaf
        shard["in_shardings"] = tuple(
            jax.tree_util.tree_leaves(jax.tree_util.tree_map(lambda s, a: jax.tree_util.tree_map(lambda _: s, a), tuple(shard["in_shardings"]), tuple(args)))
        )
    try:
        exported = export.export(jax.jit(flat, **shard))(*specs)
        blob = exported.serialize()
        payload = pickle.dumps(("exported", bytes(blob), out_tree[0]))
    except ImportError as e:  # serialising needs flatbuffers (a dependency): no marker, try again once installed
        print(f"jaxsoccer: trace cache off for this program ({e})", file=sys.stderr)
        return None
    except Exception as e:
        if not any(w in str(e).lower() for w in _NOT_EXPORTABLE):
            raise  # an error in ``fn`` itself, which jax.jit would raise too
        # e.g. a host callback, which a serialised program cannot hold
        print(f"jaxsoccer: trace cache: {flat.__name__} is traced in every process ({type(e).__name__}: {str(e).splitlines()[0][:160]})", file=sys.stderr)
        try:
            _write(path, pickle.dumps(("plain", b"", None)))
        except OSError:
            pass
        return None
    try:
        _write(path, payload)
    except OSError as e:
        print(f"jaxsoccer: trace cache: cannot write {path} ({e.strerror}); the program is traced again next time", file=sys.stderr)
    return export.deserialize(blob), out_tree[0]


class cached:
    """``jax.jit(fn, **jit_kwargs)`` through the trace cache, for any argument signature:
    ``step = trace_cache.cached(jax.vmap(env.step), key=...)`` then ``step(keys, states, actions,
    params)``. One ``jax.jit``, so a call costs what a jitted call costs; the program of each new
    signature is looked up (or traced and stored) while JAX traces it. No shardings: use
    :func:`jit` for those. With the cache off it is plain ``jax.jit``."""

    def __init__(self, fn: Callable, *, key: str, **jit_kwargs):
        if "in_shardings" in jit_kwargs or "out_shardings" in jit_kwargs:
            raise ValueError("trace_cache.cached takes no shardings; use trace_cache.jit(fn, args, key=..., in_shardings=...)")
        self._fn, self._key, self._kw = fn, key, jit_kwargs
        self._jitted = jax.jit(self._trace, **jit_kwargs)
        self.__name__ = getattr(fn, "__name__", "program")

    def _trace(self, *args):  # runs while JAX traces a new signature
        found = _program(self._fn, args, self._key, self._kw)
        return self._fn(*args) if found is None else _calling(*found, self.__name__)(*args)

    def __call__(self, *args):
        return self._jitted(*args)
