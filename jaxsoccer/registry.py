"""The name -> environment registry behind ``jaxsoccer.make`` and ``jaxsoccer.register``.

A factory takes keyword overrides and returns ``(env, env_params)``. The built-in scenarios of
:mod:`jaxsoccer.game.scenarios` are registered when this module is imported; other modules (the
learners' probe MDPs in :mod:`jaxsoccer.algos.probe_envs`) and users add theirs with
``register(name, factory)``.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
from typing import Callable, Dict

from jaxsoccer.env import SoccerEnv
from jaxsoccer.game import hooks, rewards
from jaxsoccer.game.params import EnvConfig, EnvParams
from jaxsoccer.game.scenarios import SCENARIOS
from jaxsoccer.physics import PhysicsParams
from jaxsoccer.util import trace_cache

_REGISTRY: Dict[str, Callable] = {}
_CFG_FIELDS = {f.name for f in dataclasses.fields(EnvConfig)}


def register(name: str, factory: Callable, *, overwrite: bool = False) -> None:
    """Register ``factory(**overrides) -> (env, params)`` under ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"scenario name must be a non-empty string, got {name!r}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"scenario {name!r} is already registered; pass overwrite=True to replace it")
    _REGISTRY[name] = factory
    trace_cache.depends_on(factory)  # programs stored on disk follow edits of the factory's module


def registered() -> list:
    """Sorted list of the registered names."""
    return sorted(_REGISTRY)


def _hook_names(overrides: dict) -> dict:
    """``reward`` / ``spawn`` overrides given as functions, registered (game.hooks) and replaced by
    their names, so the EnvConfig stays a hashable, serialisable config."""
    out = dict(overrides)
    if callable(out.get("reward")):
        out["reward"] = rewards.register_reward(hooks.hook_name(out["reward"]), out["reward"], overwrite=True)
    if callable(out.get("spawn")):
        out["spawn"] = hooks.register_spawn(hooks.hook_name(out["spawn"]), out["spawn"], overwrite=True)
    return out


def sized_name(base: EnvConfig, cfg: EnvConfig) -> str:
    """``cfg``'s scenario name when its team sizes were overridden on ``base``: the base name with
    its "NvM" replaced by the new totals (``2v2`` + one more scripted attacker: ``3v2``) and, when
    the controlled players changed too, ``_agents{offense}v{defense}`` appended."""
    sizes = ("offense_agents", "offense_npcs", "defense_agents", "defense_npcs", "agent_play_goalie")
    if all(getattr(base, f) == getattr(cfg, f) for f in sizes) or cfg.name != base.name:
        return cfg.name
    n_off, n_def = cfg.offense_agents + cfg.offense_npcs, cfg.defense_agents + cfg.defense_npcs
    totals = f"{n_off}v{n_def}"
    name = re.sub(r"\d+v\d+", totals, base.name, count=1) if re.search(r"\d+v\d+", base.name) else f"{base.name}_{totals}"
    if (cfg.offense_agents, cfg.defense_agents, cfg.agent_play_goalie) != (base.offense_agents, base.defense_agents, base.agent_play_goalie):
        name += f"_agents{cfg.offense_agents}v{cfg.defense_agents}" + ("g" if cfg.agent_play_goalie else "")
    return name


def make_from_config(cfg: EnvConfig, **param_overrides):
    """``(env, params)`` for an ``EnvConfig``; keyword overrides of EnvParams / PhysicsParams fields."""
    env = SoccerEnv(cfg)
    return env, env.default_params(**param_overrides)


def scenario_factory(base: EnvConfig, **param_defaults):
    """A registry factory for ``base``: overrides of ``EnvConfig`` fields replace the config's, the
    others are parameter overrides on top of ``param_defaults``."""

    def factory(**overrides):
        overrides = _hook_names(overrides)
        cfg_over = {k: v for k, v in overrides.items() if k in _CFG_FIELDS}
        par_over = {k: v for k, v in overrides.items() if k not in _CFG_FIELDS}
        merged = dict(param_defaults)
        merged.update(par_over)
        cfg = dataclasses.replace(base, **cfg_over)
        return make_from_config(cfg.replace(name=sized_name(base, cfg)), **merged)

    factory.override_keys = OVERRIDE_KEYS
    return factory


# the keyword overrides a built-in scenario takes, by kind
OVERRIDE_KEYS = {
    "EnvConfig": frozenset(_CFG_FIELDS),
    "EnvParams": frozenset(EnvParams.__dataclass_fields__) - {"physics"},
    "PhysicsParams": frozenset(PhysicsParams.__dataclass_fields__),
}


def override_keys(name: str):
    """``{kind: keys}`` of the keyword overrides the factory registered under ``name`` accepts,
    when it declares them (a ``override_keys`` attribute, as every built-in scenario has); None
    for an unknown name or a factory that does not say."""
    return getattr(_REGISTRY.get(name), "override_keys", None)


def unknown_override_message(name: str, keys) -> str:
    """'' when ``make(name, **{k: ... for k in keys})`` takes every key, else an error message that
    names the unknown keys, the close matches and the allowed ones."""
    allowed = override_keys(name)
    if allowed is None:
        return ""
    every = set().union(*allowed.values())
    bad = sorted(k for k in keys if k not in every)
    if not bad:
        return ""
    hints = []
    for k in bad:
        close = difflib.get_close_matches(k, sorted(every), n=2)
        if close:
            hints.append(f"{k!r}: did you mean {' or '.join(repr(c) for c in close)}?")
    parts = [f"{kind} fields: {', '.join(sorted(v))}" for kind, v in allowed.items() if kind != "PhysicsParams"]
    if "PhysicsParams" in allowed:
        parts.append("or any PhysicsParams field (jaxsoccer.physics.PhysicsParams, e.g. ball_decay, player_speed_max)")
    return (
        f"unknown override(s) {', '.join(repr(k) for k in bad)} for scenario {name!r}"
        + (f" ({'; '.join(hints)})" if hints else "")
        + "; allowed: "
        + "; ".join(parts)
    )


def make(name_or_config, **overrides):
    """``(env, params)`` for a registered name, or for an ``EnvConfig``."""
    if isinstance(name_or_config, str):
        if name_or_config not in _REGISTRY:
            raise ValueError(f"unknown scenario {name_or_config!r}; registered: {', '.join(sorted(_REGISTRY))}")
        return _REGISTRY[name_or_config](**overrides)
    if isinstance(name_or_config, EnvConfig):
        overrides = _hook_names(overrides)
        cfg_over = {k: overrides.pop(k) for k in ("reward", "spawn") if k in overrides}
        return make_from_config(name_or_config.replace(**cfg_over), **overrides)
    raise ValueError(f"make() takes a scenario name or an EnvConfig, got {type(name_or_config).__name__}")


for _name, (_cfg, _defaults) in SCENARIOS.items():
    register(_name, scenario_factory(_cfg, **_defaults), overwrite=True)
