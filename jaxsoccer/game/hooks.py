"""Research hooks: user reward and spawn functions, registered by name so an ``EnvConfig`` (a
static, hashable, serialisable config) names them as it names the built-in ones.

* A **reward hook** ``reward(prev_state, state, status, params) -> (A,)`` (pure, jittable): the
  per-agent reward of one cycle, from the state before it, the state after it (before any reset),
  the cycle's HFO status and the EnvParams. Select it with ``EnvConfig.reward = name`` (or
  ``jaxsoccer.make(..., reward=fn)``, which registers ``fn`` under :func:`hook_name`); it appears
  in ``info["reward_terms"]`` under its name.
* A **spawn hook** ``spawn(key, params, layout) -> dict`` (pure, jittable): where a trial starts.
  Keys: ``ball_pos`` (2,), ``pos`` (P, 2) of every player in slot order (``layout``: offense slots
  first, then defense; ``layout.side`` / ``unum`` / ``goalie`` say who is who), optionally
  ``ball_vel`` (2,), ``vel`` (P, 2) and ``body`` (P,) (radians; default: kept from the last
  trial). Positions are metres in the server frame (offense attacks +x, goal at x = 52.5).
  Select it with ``EnvConfig.spawn = name`` (or ``make(..., spawn=fn)``); ``"hfo"`` is HFO's.
* A **defense-module hook** ``module(module_params, features, block1, block2) -> (block1, block2)``
  (pure, jittable, per defender): replaces the scripted agent2d field defenders' off-ball
  decisions (``jaxsoccer.behaviours.defence_module``: block 1 of ``BLOCK1``, block 2 of
  ``BLOCK2``) from the defender's features (``jaxsoccer.game.defence_decisions``) and the expert's
  own decisions (return them to keep a block). ``module_params`` is ``EnvParams.defense_module_params``
  (a traced pytree, e.g. network weights). Select it with ``EnvConfig.defense_module = name``;
  ``"expert"`` (the default) is the scripted module itself.
* A **shot-gate hook** ``gate(gate_params, features) -> probability`` (pure, jittable): whether the
  scripted agent2d attacker takes its planned shot (``jaxsoccer.game.shot_gate``: taken where the
  probability is >= 0.5). ``gate_params`` is ``EnvParams.shot_gate_params``. Select it with
  ``EnvConfig.shot_gate = name``; ``"none"`` (the default) is agent2d's own rule.
"""

from __future__ import annotations

from typing import Callable, Dict

from jaxsoccer.util import trace_cache

_HOOKS: Dict[str, Dict[str, Callable]] = {"reward": {}, "spawn": {}, "defense_module": {}, "shot_gate": {}}
SPAWN_KEYS = ("ball_pos", "pos", "ball_vel", "vel", "body")


def hook_name(fn: Callable) -> str:
    """The name a function is registered under when passed directly: ``module.qualname``."""
    return f"{getattr(fn, '__module__', None) or 'user'}.{getattr(fn, '__qualname__', None) or repr(fn)}"


def _register(kind: str, name: str, fn: Callable, builtin, overwrite: bool) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"a {kind} hook needs a non-empty name, got {name!r}")
    if not callable(fn):
        raise ValueError(f"{kind} hook {name!r}: {fn!r} is not callable")
    if name in builtin:
        raise ValueError(f"{kind} {name!r} is built in; register the hook under another name")
    old = _HOOKS[kind].get(name)
    if old is not None and old is not fn and not overwrite:
        raise ValueError(f"a different {kind} hook is already registered as {name!r}; pass overwrite=True to replace it")
    _HOOKS[kind][name] = fn
    trace_cache.depends_on(fn)  # programs stored on disk follow edits of the hook's module
    return name


def register_reward(name: str, fn: Callable, *, overwrite: bool = False, builtin=()) -> str:
    """Register ``fn(prev_state, state, status, params) -> (A,)`` as reward ``name``; returns the name."""
    return _register("reward", name, fn, builtin, overwrite)


def register_spawn(name: str, fn: Callable, *, overwrite: bool = False) -> str:
    """Register ``fn(key, params, layout) -> dict`` as spawn ``name``; returns the name."""
    return _register("spawn", name, fn, ("hfo",), overwrite)


def register_defense_module(name: str, fn: Callable, *, overwrite: bool = False) -> str:
    """Register ``fn(module_params, features, block1, block2) -> (block1, block2)`` as defense module ``name``."""
    return _register("defense_module", name, fn, ("expert",), overwrite)


def register_shot_gate(name: str, fn: Callable, *, overwrite: bool = False) -> str:
    """Register ``fn(gate_params, features) -> probability`` as shot gate ``name``."""
    return _register("shot_gate", name, fn, ("none",), overwrite)


def resolve(kind: str, name: str, builtin: str, register_with: str):
    """The registered ``kind`` hook ``name``; None for the built-in ``builtin``; otherwise a
    ValueError naming the allowed names and ``register_with`` (the function that adds one)."""
    if name == builtin:
        return None
    fn = _HOOKS[kind].get(name)
    if fn is None:
        known = registered(kind)
        raise ValueError(
            f"unknown {kind} {name!r}; {builtin!r} or a registered {kind.replace('_', '-')} hook "
            f"({', '.join(known) if known else 'none registered'}; jaxsoccer.game.hooks.{register_with}(name, fn) adds one)"
        )
    return fn


def get(kind: str, name: str):
    """The registered hook, or None."""
    return _HOOKS[kind].get(name)


def registered(kind: str) -> list:
    return sorted(_HOOKS[kind])
