"""The name -> environment registry behind ``jaxsoccer.make`` and ``jaxsoccer.register``.

A factory takes keyword overrides and returns ``(env, env_params)``. Scenario modules register their
names on import; users add their own with ``register(name, factory)``.
"""
from __future__ import annotations

from typing import Callable, Dict

_REGISTRY: Dict[str, Callable] = {}


def register(name: str, factory: Callable, *, overwrite: bool = False) -> None:
    """Register ``factory(**overrides) -> (env, params)`` under ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"scenario name must be a non-empty string, got {name!r}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"scenario {name!r} is already registered; pass overwrite=True to replace it")
    _REGISTRY[name] = factory


def registered() -> list:
    """Sorted list of the registered names."""
    _load_builtin()
    return sorted(_REGISTRY)


def make(name_or_config, **overrides):
    """``(env, params)`` for a registered name, or for an environment config object."""
    _load_builtin()
    if isinstance(name_or_config, str):
        if name_or_config not in _REGISTRY:
            raise ValueError(f"unknown scenario {name_or_config!r}; registered: {', '.join(sorted(_REGISTRY))}")
        return _REGISTRY[name_or_config](**overrides)
    maker = getattr(name_or_config, "make_env", None)
    if maker is None:
        raise ValueError(f"make() takes a scenario name or an EnvConfig, got {type(name_or_config).__name__}")
    return maker(**overrides)


_LOADED = False


def _load_builtin():
    """Import the modules that register the built-in scenarios (once)."""
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    import importlib

    for mod in ("jaxsoccer.scenarios", "jaxsoccer.algos.probe_envs"):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as e:  # module not written yet in this build
            if e.name != mod:
                raise
