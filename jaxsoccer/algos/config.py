"""YAML training configs -> nested frozen dataclasses, with errors that name the key.

A config has three sections: ``env`` (scenario name and overrides passed through to
``jaxsoccer.registry.make``), ``algo`` (learner, network, replay, exploration) and ``train``
(seeds, vectorised envs, budget, chunking, evaluation, checkpoints, sweep grid). Every dataclass is
frozen and hashable, so a config can key a cache of compiled functions.

Errors: unknown keys, wrong types and bad values raise :class:`ConfigError` (a ``ValueError``)
naming the dotted key path, the value and what is allowed. ``load_config`` turns a missing or
unreadable file into the same error type.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import math
import re
import typing
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import yaml

from jaxsoccer.algos.config_fields import (  # noqa: F401  (re-exported: the schema's parts)
    ACTIVATIONS,
    INITS,
    APGConfig,
    DemonstrationsConfig,
    EpsilonConfig,
    NetworkConfig,
    NoiseConfig,
    PQNConfig,
    SuccessReplayConfig,
    _at_least,
    _f,
    _layers,
    _nonneg,
    _opt_positive,
    _positive,
    _unit,
    _unit_open,
)
from jaxsoccer.util.imports import import_modules


class ConfigError(ValueError):
    """A config key, value or file is invalid; the message names the key path and what is allowed."""


# ---------------------------------------------------------------------------------------------
# YAML loading (floats such as 1e-4 parse as numbers, which plain PyYAML reads as strings)
# ---------------------------------------------------------------------------------------------
class _Loader(yaml.SafeLoader):
    """YAML with jaxsoccer's float rule (``1e-4`` is a number) and no duplicate keys."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first at line {seen[key] + 1}); a key may appear once per mapping", key_node.start_mark
                )
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_FLOAT_RE = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+0123456789."))


def parse_scalar(text: str):
    """Parse one ``--set`` value as a YAML scalar/flow value (``1e-4`` -> float, ``[1, 2]`` -> list)."""
    try:
        return yaml.load(text, Loader=_Loader) if text.strip() != "" else ""
    except yaml.YAMLError as e:
        raise ConfigError(f"cannot parse value {text!r} as YAML: {e}") from None


# ---------------------------------------------------------------------------------------------
# Schema
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AlgoConfig:
    """Learner settings. ``name`` picks DQN (with double/dueling flags) or DDPG (three forms)."""

    name: str = _f("dqn", lambda v: None if v in ("dqn", "ddpg", "pqn", "apg") else "one of ('dqn', 'ddpg', 'pqn', 'apg')")
    gamma: float = _f(0.99, _unit)
    lr: float = _f(1e-4, _positive, "DQN learning rate (Adam)")
    lr_end: Optional[float] = _f(
        None, _opt_positive, "DQN: decay the learning rate linearly from lr to lr_end over the run's gradient updates; null = constant"
    )
    batch_size: int = _f(32, _at_least(1))
    buffer_size: int = _f(100_000, _at_least(1), "replay capacity in transitions (rounded up to whole env steps)")
    learning_starts: int = _f(1_000, _at_least(0), "env steps before the first gradient update")
    train_every: int = _f(1, _at_least(1), "vectorised env steps between training phases")
    gradient_steps: int = _f(1, _at_least(1), "gradient updates per training phase")
    max_grad_norm: Optional[float] = _f(10.0, _opt_positive, "global-norm gradient clipping; null = off")
    loss: str = _f("huber", lambda v: None if v in ("huber", "mse") else "one of ('huber', 'mse')")
    huber_delta: float = _f(1.0, _positive)
    double: bool = _f(False, None, "Double DQN: the target net evaluates the online argmax")
    dueling: bool = _f(False, None, "dueling head V + A - mean(A)")
    target_update: str = _f("hard", lambda v: None if v in ("hard", "polyak") else "one of ('hard', 'polyak')")
    target_update_every: int = _f(1_000, _at_least(1), "hard target update period in gradient updates")
    tau: float = _f(0.005, _unit_open, "Polyak rate per gradient update")
    frame_stack: int = _f(1, _at_least(1), "observations stacked per input (seed 001: 32, seed 002: 4)")
    advantage_learning: float = _f(
        0.0,
        lambda v: None if 0.0 <= v < 1.0 else "a number in [0, 1)",
        "DQN: Bellemare et al.'s (2016) advantage learning, alpha: the target loses "
        "alpha * (max_b Q_target(s, b) - Q_target(s, a)), which widens the action gaps "
        "(argmax unchanged); 0 = off (plain Q-learning targets)",
    )
    policy_average: float = _f(
        0.0,
        _unit,
        "DQN: the saved and evaluated policy uses an exponential moving "
        "average of the online parameters, updated with this rate per gradient update "
        "(acting during training keeps the online ones unless act_with_average); 0 = the online parameters",
    )
    act_with_average: bool = _f(
        False, None, "DQN with policy_average > 0: act during training with the averaged parameters too, so the replay holds the saved policy's own states"
    )
    n_step: int = _f(
        1,
        _at_least(1),
        "n-step returns: rewards summed over up to n steps of a stream (stopping at an episode end) before bootstrapping with gamma^n; 1 = one-step TD",
    )
    bootstrap_on_truncation: bool = _f(
        True,
        None,
        "bootstrap through an OUT_OF_TIME by HFO's frame limit (frames_per_trial), a time limit; the papers: false (every trial end terminal)",
    )
    bootstrap_on_untouched: bool = _f(
        False,
        None,
        "bootstrap through an OUT_OF_TIME by HFO's untouched-ball rule (untouched_time); default false: the trial ends as a loss, like OUT_OF_BOUNDS",
    )
    adam_eps: float = _f(1e-8, _positive)
    reward_scale: float = _f(
        1.0,
        _positive,
        "rewards are multiplied by this before the learner sees them (logged returns stay in env units); < 1 tames the +-1000 rewards of seeds 002 / 004",
    )
    normalise_obs: bool = _f(
        False, None, "DDPG / APG: map each observation feature from its bounds (the env's observation space) to [-1, 1] at the networks' input"
    )
    network: NetworkConfig = NetworkConfig()
    epsilon: EpsilonConfig = EpsilonConfig()
    success_replay: SuccessReplayConfig = SuccessReplayConfig()
    demonstrations: DemonstrationsConfig = DemonstrationsConfig()
    pqn: PQNConfig = PQNConfig()
    apg: APGConfig = APGConfig()
    # DDPG
    form: str = _f(
        "auto",
        lambda v: None if v in ("auto", "continuous", "parameterised", "discrete") else "one of ('auto', 'continuous', 'parameterised', 'discrete')",
        "DDPG form; auto: from the env's action space",
    )
    actor_lr: float = _f(1e-4, _positive)
    critic_lr: float = _f(1e-3, _positive)
    inverting_gradients: Optional[bool] = _f(None, None, "bound the actor with inverting gradients (null: on for parameterised, off = tanh otherwise)")
    actor: NetworkConfig = NetworkConfig()
    critic: NetworkConfig = NetworkConfig()
    noise: NoiseConfig = NoiseConfig()


@dataclass(frozen=True)
class EnvSection:
    """Scenario name for ``registry.make`` and keyword overrides passed through unchanged."""

    scenario: str = _f("1v0", lambda v: None if v else "a non-empty scenario name")
    overrides: Tuple[Tuple[str, Any], ...] = _f((), None, "keyword overrides for make()")
    defense: Optional[bool] = _f(None, None, "report defense_success_rate; null: scenario starts with 'defense'")
    imports: Tuple[str, ...] = _f(
        (), None, "modules (names or .py paths) imported before the env is built: they register scenarios, reward / spawn hooks, torsos"
    )

    def overrides_dict(self) -> Dict[str, Any]:
        return {k: _thaw(v) for k, v in self.overrides}

    @property
    def is_defense(self) -> bool:
        return bool(self.defense) if self.defense is not None else self.scenario.startswith("defense")


@dataclass(frozen=True)
class TrainSection:
    """Budget and bookkeeping: seeds, vectorised envs, chunking, evaluation, checkpoints, sweep."""

    seed: int = _f(0, _at_least(0))
    seeds: int = _f(1, _at_least(1), "independent seeds, vmapped")
    num_envs: int = _f(16, _at_least(1), "vectorised environments per seed")
    total_env_steps: int = _f(100_000, _at_least(1), "env steps per seed (rounded up to whole chunks)")
    chunk_env_steps: int = _f(10_000, _at_least(1), "env steps per log chunk (rounded to whole iterations)")
    eval_episodes: int = _f(1_000, _at_least(1), "evaluation episodes pooled over the seeds")
    eval_max_steps: int = _f(10_000, _at_least(1), "cap on the steps of one evaluation rollout")
    eval_epsilon: float = _f(
        0.0,
        _unit,
        "evaluation policy: a uniformly random legal action with this probability, "
        "else the greedy one; 0 = greedy (Mnih et al. 2015 evaluate Atari DQN at 0.05)",
    )
    checkpoint_every: int = _f(10, _at_least(1), "chunks between checkpoints")
    sweep: Tuple[Tuple[str, Tuple[Any, ...]], ...] = _f((), None, "grid: dotted key -> list of values")


@dataclass(frozen=True)
class Config:
    env: EnvSection = EnvSection()
    algo: AlgoConfig = AlgoConfig()
    train: TrainSection = TrainSection()


# Numeric settings that are traced (hyperparameter pytree) and may appear in ``train.sweep``.
SWEEPABLE = (
    "algo.gamma",
    "algo.lr",
    "algo.max_grad_norm",
    "algo.huber_delta",
    "algo.target_update_every",
    "algo.tau",
    "algo.bootstrap_on_truncation",
    "algo.bootstrap_on_untouched",
    "algo.adam_eps",
    "algo.epsilon.start",
    "algo.epsilon.end",
    "algo.epsilon.steps",
    "algo.success_replay.prob",
    "algo.actor_lr",
    "algo.critic_lr",
    "algo.noise.sigma",
    "algo.noise.theta",
    "algo.pqn.lam",
)


# ---------------------------------------------------------------------------------------------
# dict -> dataclass with validation
# ---------------------------------------------------------------------------------------------
def _freeze(v):
    if isinstance(v, dict):
        return tuple((str(k), _freeze(x)) for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return tuple(_freeze(x) for x in v)
    return v


def _thaw(v):
    if isinstance(v, tuple):
        return [_thaw(x) for x in v]
    return v


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _coerce(path: str, value, tp):
    """Check/convert ``value`` against the annotation ``tp``; raise ConfigError naming ``path``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union and type(None) in args:
        if value is None:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _coerce(path, value, inner)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{path}: expected true or false, got {value!r}")
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return int(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ConfigError(f"{path}: expected a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis and args[0] is str:
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list of strings, got {value!r}")
        return tuple(_coerce(f"{path}[{i}]", x, str) for i, x in enumerate(value))
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis and args[0] is int:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list of integers, got {value!r}")
        return tuple(_coerce(f"{path}[{i}]", x, int) for i, x in enumerate(value))
    raise TypeError(f"unsupported annotation {tp} at {path}")


def _build(cls, raw, path: str):
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{path or 'config'}: expected a mapping of keys, got {raw!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    for k in raw:
        if k not in names:
            where = f"{path}.{k}" if path else str(k)
            close = difflib.get_close_matches(str(k), names, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"unknown key {where!r}{hint}; allowed keys here: {', '.join(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        sub = f"{path}.{f.name}" if path else f.name
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            kwargs[f.name] = _build(tp, raw.get(f.name), sub)
            continue
        if f.name not in raw:
            continue
        v = raw[f.name]
        if cls is EnvSection and f.name == "overrides":
            if v is None:
                v = {}
            if not isinstance(v, dict):
                raise ConfigError(f"{sub}: expected a mapping of make() keyword overrides, got {v!r}")
            kwargs[f.name] = tuple((str(k), _freeze(x)) for k, x in v.items())
            continue
        if cls is TrainSection and f.name == "sweep":
            kwargs[f.name] = _parse_sweep(sub, v)
            continue
        v = _coerce(sub, v, tp)
        check = f.metadata.get("check")
        if check is not None and v is not None:
            err = check(v)
            if err:
                raise ConfigError(f"{sub}: got {v!r}, allowed: {err}")
        kwargs[f.name] = v
    return cls(**kwargs)


def _parse_sweep(path, v):
    if v is None:
        return ()
    if not isinstance(v, dict):
        raise ConfigError(f"{path}: expected a mapping 'dotted.key: [values]', got {v!r}")
    out = []
    for k, vals in v.items():
        if k not in SWEEPABLE:
            raise ConfigError(f"{path}: key {k!r} cannot be swept; sweepable keys: {', '.join(SWEEPABLE)}")
        if not isinstance(vals, (list, tuple)) or len(vals) == 0:
            raise ConfigError(f"{path}.{k}: expected a non-empty list of values, got {vals!r}")
        out.append((str(k), tuple(vals)))
    return tuple(out)


def _cross_checks(cfg: Config):
    from jaxsoccer import registry  # the env layer (imported late: config files parse without it)

    msg = registry.unknown_override_message(cfg.env.scenario, [k for k, _ in cfg.env.overrides])
    if msg:
        raise ConfigError(f"env.overrides: {msg}")
    a = cfg.algo
    if a.epsilon.end > a.epsilon.start and a.epsilon.schedule in ("linear", "step"):
        raise ConfigError(f"algo.epsilon.end: got {a.epsilon.end!r}, allowed: a value <= algo.epsilon.start ({a.epsilon.start!r})")
    t = cfg.train
    if t.chunk_env_steps > t.total_env_steps:
        raise ConfigError(
            f"train.chunk_env_steps: got {t.chunk_env_steps!r}, allowed: <= train.total_env_steps ({t.total_env_steps}); one chunk would run past the budget"
        )
    if a.learning_starts >= t.total_env_steps:
        raise ConfigError(
            f"algo.learning_starts: got {a.learning_starts!r}, allowed: < train.total_env_steps ({t.total_env_steps}); the run would end before its first update"
        )
    if a.buffer_size < a.batch_size:
        raise ConfigError(f"algo.buffer_size: got {a.buffer_size!r}, allowed: >= algo.batch_size ({a.batch_size})")
    if a.buffer_size < t.num_envs:
        raise ConfigError(f"algo.buffer_size: got {a.buffer_size!r}, allowed: >= train.num_envs ({t.num_envs}), one vectorised step")
    if a.n_step > a.buffer_size:
        raise ConfigError(f"algo.n_step: got {a.n_step!r}, allowed: <= algo.buffer_size ({a.buffer_size})")
    dm = a.demonstrations
    if dm.behaviour != "none" and a.name != "ddpg":
        raise ConfigError(f"algo.demonstrations.behaviour: got {dm.behaviour!r}, allowed: 'none' when algo.name is {a.name!r} (a DDPG option)")
    if (dm.behaviour != "none") != (dm.env_steps > 0):
        raise ConfigError(f"algo.demonstrations.env_steps: got {dm.env_steps!r}, allowed: > 0 with a behaviour, 0 without (behaviour: {dm.behaviour!r})")
    if a.advantage_learning > 0 and a.name != "dqn":
        raise ConfigError(f"algo.advantage_learning: got {a.advantage_learning!r}, allowed: 0 when algo.name is {a.name!r} (it is a DQN option)")
    if a.policy_average > 0 and a.name != "dqn":
        raise ConfigError(f"algo.policy_average: got {a.policy_average!r}, allowed: 0 when algo.name is {a.name!r} (it is a DQN option)")
    if a.act_with_average and not a.policy_average > 0:
        raise ConfigError(f"algo.act_with_average: got {a.act_with_average!r}, allowed: false unless algo.policy_average > 0 (got {a.policy_average!r})")
    if a.normalise_obs and a.name not in ("ddpg", "apg"):
        raise ConfigError(f"algo.normalise_obs: got true, allowed: false when algo.name is {a.name!r} (a DDPG / APG option)")
    if a.name in ("dqn", "pqn") and a.form != "auto":
        raise ConfigError(f"algo.form: got {a.form!r}, allowed: 'auto' when algo.name is {a.name!r}")
    if a.name == "pqn":
        for flag, bad in (("double", a.double), ("dueling", a.dueling), ("success_replay.enabled", a.success_replay.enabled), ("n_step", a.n_step != 1)):
            if bad:
                raise ConfigError(f"algo.{flag}: got {get_path(a, flag)!r}, allowed: its default when algo.name is 'pqn' (no replay, no target network)")
        samples = t.num_envs * a.pqn.rollout_steps
        if samples % a.pqn.minibatches:
            raise ConfigError(
                f"algo.pqn.minibatches: got {a.pqn.minibatches!r}, allowed: a divisor of train.num_envs x algo.pqn.rollout_steps ({samples}) so the rollout splits evenly"
            )
    # every sweep point must be a valid config
    for point in sweep_points(cfg):
        raw = to_dict(cfg)
        for k, v in point.items():
            _set_path(raw, k, v)
        raw["train"]["sweep"] = None
        _build(Config, raw, "")


def from_dict(raw) -> Config:
    """Validate a nested dict (as read from YAML) into a :class:`Config`."""
    cfg = _build(Config, raw, "")
    try:
        import_modules(cfg.env.imports)  # they register what the env section names
    except ValueError as e:
        raise ConfigError(f"env.imports: {e}") from None
    _cross_checks(cfg)
    return cfg


def with_imports(cfg: Config, modules: Sequence[str]) -> Config:
    """``cfg`` with ``modules`` (already imported, e.g. by ``--import``) added to ``env.imports``."""
    extra = tuple(m for m in modules if m not in cfg.env.imports)
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, imports=cfg.env.imports + extra)) if extra else cfg


def to_dict(cfg) -> Dict[str, Any]:
    """The config as plain nested dicts/lists (round-trips through :func:`from_dict`)."""
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = to_dict(v)
        elif f.name == "overrides":
            out[f.name] = {k: _thaw(x) for k, x in v}
        elif f.name == "sweep":
            out[f.name] = {k: list(vals) for k, vals in v}
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        else:
            out[f.name] = v
    return out


def dump_yaml(cfg: Config) -> str:
    return yaml.safe_dump(to_dict(cfg), sort_keys=False, default_flow_style=None)


def _set_path(raw: dict, dotted: str, value):
    parts = dotted.split(".")
    if any(p == "" for p in parts):
        raise ConfigError(f"--set: bad key {dotted!r}; expected a dotted path like algo.lr")
    node = raw
    for i, p in enumerate(parts[:-1]):
        nxt = node.get(p)
        if nxt is None:
            nxt = node[p] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(f"--set {dotted}: {'.'.join(parts[: i + 1])!r} is not a section")
        node = nxt
    node[parts[-1]] = value


def apply_overrides(raw: dict, sets: Sequence[str]) -> dict:
    """Apply ``key.path=value`` strings (values parsed as YAML scalars) to a raw config dict."""
    for s in sets:
        if "=" not in s:
            raise ConfigError(f"--set {s!r}: expected key.path=value")
        k, v = s.split("=", 1)
        _set_path(raw, k.strip(), parse_scalar(v))
    return raw


def load_config(path, sets: Sequence[str] = ()) -> Config:
    """Read a YAML config file, apply ``--set`` overrides and validate it."""
    try:
        with open(path, "r", encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read config file {path}: {e}") from None
    try:
        raw = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as e:
        raise ConfigError(f"config file {path} is not valid YAML: {e}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"config file {path}: top level must be a mapping with env/algo/train sections")
    apply_overrides(raw, sets)
    return from_dict(raw)


def loads(text: str, sets: Sequence[str] = ()) -> Config:
    """Like :func:`load_config` for YAML text."""
    try:
        raw = yaml.load(text, Loader=_Loader) or {}
    except yaml.YAMLError as e:
        raise ConfigError(f"config is not valid YAML: {e}") from None
    return from_dict(apply_overrides(raw, sets))


def get_path(cfg, dotted: str):
    node = cfg
    for p in dotted.split("."):
        node = getattr(node, p)
    return node


def sweep_points(cfg: Config) -> List[Dict[str, Any]]:
    """The sweep grid as a list of ``{dotted key: value}`` (one empty dict when there is no sweep)."""
    if not cfg.train.sweep:
        return [{}]
    keys = [k for k, _ in cfg.train.sweep]
    return [dict(zip(keys, combo)) for combo in itertools.product(*[v for _, v in cfg.train.sweep])]
