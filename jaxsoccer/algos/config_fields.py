"""The field helper, value checks and the sub-sections of a training config's ``algo`` section
(network, exploration, success replay, demonstrations, PQN, APG); :mod:`jaxsoccer.algos.config` assembles them
into the whole schema and parses YAML into it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Tuple


def _f(default, check=None, doc=""):
    """A dataclass field with a validator ``check(value) -> error string or None``."""
    kw = {"metadata": {"check": check, "doc": doc}}
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples for defaults")
    return field(default=default, **kw)


def _positive(v):
    return None if v > 0 else "a number > 0"


def _nonneg(v):
    return None if v >= 0 else "a number >= 0"


def _unit(v):
    return None if 0.0 <= v <= 1.0 else "a number in [0, 1]"


def _unit_open(v):
    return None if 0.0 < v <= 1.0 else "a number in (0, 1]"


def _at_least(n):
    return lambda v: None if v >= n else f"an integer >= {n}"


def _layers(v):
    return None if all(h >= 1 for h in v) else "a list of layer widths >= 1"


def _opt_positive(v):
    return None if v is None or v > 0 else "null or a number > 0"


ACTIVATIONS = ("relu", "tanh", "elu", "leaky_relu", "gelu", "silu")
INITS = ("lecun", "he", "glorot", "orthogonal")


@dataclass(frozen=True)
class NetworkConfig:
    """An MLP (optionally after a pluggable torso): hidden widths, activation and weight init."""

    hidden: Tuple[int, ...] = _f((256, 256), _layers, "hidden layer widths of the MLP torso")
    dueling_hidden: Tuple[int, ...] = _f((), _layers, "DQN dueling: hidden widths of each of the V and A streams")
    activation: str = _f("relu", lambda v: None if v in ACTIVATIONS else f"one of {ACTIVATIONS}")
    init: str = _f("lecun", lambda v: None if v in INITS else f"one of {INITS}", "kernel init (seed 004: he)")
    torso: str = _f("mlp", None, "name of a registered torso (jaxsoccer.algos.networks.register_torso)")
    layer_norm: Optional[bool] = _f(None, None, "LayerNorm after each hidden Dense layer (before the activation); null = on for pqn, off otherwise")


@dataclass(frozen=True)
class EpsilonConfig:
    """Epsilon-greedy schedule over total env steps: linear annealing, abrupt step, constant or none."""

    schedule: str = _f("linear", lambda v: None if v in ("linear", "step", "constant", "none") else "one of ('linear', 'step', 'constant', 'none')")
    start: float = _f(1.0, _unit)
    end: float = _f(0.05, _unit)
    steps: int = _f(100_000, _at_least(1), "linear: env steps to anneal over; step: env step of the switch")


@dataclass(frozen=True)
class NoiseConfig:
    """DDPG exploration noise on the (normalised, [-1, 1]) actor output: Gaussian or Ornstein-Uhlenbeck."""

    kind: str = _f("gaussian", lambda v: None if v in ("gaussian", "ou") else "one of ('gaussian', 'ou')")
    sigma: float = _f(0.1, _nonneg)
    theta: float = _f(0.15, _unit, "OU mean reversion per step")


@dataclass(frozen=True)
class SuccessReplayConfig:
    """Seed 002's success-experience replay: successful episodes (offense: ending in GOAL; defense:
    ending any other way) are copied to a second buffer and mixed into the minibatches."""

    enabled: bool = _f(False)
    prob: float = _f(0.25, _unit, "probability that a sampled transition comes from the success buffer")
    capacity: int = _f(20_000, _at_least(1), "transitions (split evenly over the vectorised envs)")


@dataclass(frozen=True)
class DemonstrationsConfig:
    """DDPGfD-style demonstrations (seed 003): before learning, ``env_steps`` transitions of one of
    HFO's own behaviours, converted to the learner's low-level actions, go into a store of their
    own, kept for the whole run; each sampled transition comes from it with probability ``prob``."""

    behaviour: str = _f(
        "none",
        lambda v: None if v in ("none", "go_to_ball", "shoot") else "one of ('none', 'go_to_ball', 'shoot')",
        "HFO behaviour demonstrated: go_to_ball (HFO's GO_TO_BALL), shoot (the agent2d shot of HFO's SHOOT); none: no burn-in",
    )
    env_steps: int = _f(0, _nonneg, "demonstration transitions recorded before learning (not counted in the training budget)")
    prob: float = _f(0.25, _unit, "probability that a sampled transition is a demonstration")


@dataclass(frozen=True)
class PQNConfig:
    """PQN (Gallici et al., ICLR 2025): on-policy Q(lambda) over a rollout of every env, no replay
    and no target network; each iteration collects ``rollout_steps`` vectorised steps, then runs
    ``epochs`` passes over the ``rollout_steps * num_envs * agents`` samples in ``minibatches``."""

    lam: float = _f(0.65, _unit, "lambda of the Q(lambda) returns (0: one-step Q-learning targets, 1: Monte Carlo)")
    rollout_steps: int = _f(32, _at_least(1), "vectorised env steps per rollout")
    epochs: int = _f(2, _at_least(1), "passes over each rollout")
    minibatches: int = _f(8, _at_least(1), "minibatches per pass (the rollout's samples split evenly)")


@dataclass(frozen=True)
class APGConfig:
    """Analytic policy gradient (:mod:`jaxsoccer.algos.apg`): the gradient of each segment's return
    through the differentiable env; the policy learns at ``algo.actor_lr`` with ``algo.actor``'s network."""

    horizon: int = _f(32, _at_least(1), "env steps per differentiated segment (truncated backpropagation through the simulator)")
    head: str = _f(
        "direct",
        lambda v: None if v in ("direct", "polar") else "one of ('direct', 'polar')",
        "output head: 'polar' executes the first two outputs as a vector's length and angle (dash power, direction)",
    )
    straight_through: bool = _f(True, None, "straight-through derivative of HFO's quantised dash direction (PhysicsParams.dash_direction_straight_through)")
