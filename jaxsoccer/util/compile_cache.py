"""JAX's persistent compilation cache for the command-line tools.

Compiling an env step or a training loop takes tens of seconds on a CPU; the cache keeps the
compiled executables on disk so a second process with the same program loads them instead. The
CLIs (``jaxsoccer.train``, ``jaxsoccer.evaluate``, ``jaxsoccer.viz``, ``jaxsoccer.demo``) turn it
on at start; library code (``import jaxsoccer``) leaves JAX's settings alone, so research code
opts in with :func:`enable` itself.

* directory: ``$JAXSOCCER_CACHE_DIR``, else ``$XDG_CACHE_HOME/jaxsoccer/xla``, else
  ``~/.cache/jaxsoccer/xla``;
* ``JAXSOCCER_COMPILATION_CACHE=0`` (or ``off`` / ``false`` / ``no``) turns it off;
* programs that compile in under a second are not stored (JAX's default threshold);
* the traced programs are kept too, in ``jaxsoccer-traces`` inside it
  (:mod:`jaxsoccer.util.trace_cache`; ``JAXSOCCER_TRACE_CACHE=0`` turns that part off alone).
"""

from __future__ import annotations

import os
from typing import Optional

from jaxsoccer.util import trace_cache

CACHE_DIR_ENV = "JAXSOCCER_CACHE_DIR"
SWITCH_ENV = "JAXSOCCER_COMPILATION_CACHE"
_OFF = {"0", "off", "false", "no"}


def cache_dir() -> str:
    """Where the cache lives (see the module docstring)."""
    d = os.environ.get(CACHE_DIR_ENV, "").strip()
    if d:
        return os.path.abspath(os.path.expanduser(d))
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "jaxsoccer", "xla")


def enabled_by_env() -> bool:
    v = os.environ.get(SWITCH_ENV, "").strip().lower()
    return v not in _OFF


def enable(path: Optional[str] = None) -> Optional[str]:
    """Turn on JAX's persistent compilation cache at ``path`` (default :func:`cache_dir`) unless
    ``JAXSOCCER_COMPILATION_CACHE`` switches it off or JAX already has a cache directory. Returns
    the directory in use, or None when off. A directory that cannot be created leaves the cache
    off (compiling still works) and says so on stderr."""
    import sys

    import jax

    if not enabled_by_env():
        return None
    current = jax.config.jax_compilation_cache_dir
    if current:
        trace_cache.enable(os.path.join(current, trace_cache.SUBDIR))
        return current
    path = path or cache_dir()
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        print(f"jaxsoccer: compilation cache off ({path}: {e.strerror}); set {CACHE_DIR_ENV} to a writable folder", file=sys.stderr)
        return None
    jax.config.update("jax_compilation_cache_dir", path)
    trace_cache.enable(os.path.join(path, trace_cache.SUBDIR))
    return path
