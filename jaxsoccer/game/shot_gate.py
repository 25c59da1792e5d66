"""The scripted attacker's shot gate (seed 003's "AttackNN", issue 20 section 3): a model of shot
success decides whether agent2d's planned shot is taken.

A **shot-gate hook** ``gate(gate_params, features) -> probability`` (pure, jittable; ``features``
the (5,) vector of :data:`FEATURES`) is registered by name (``game.hooks.register_shot_gate``) and
selected with ``EnvConfig.shot_gate``; its parameters (e.g. network weights) are the traced pytree
``EnvParams.shot_gate_params``. The agent2d attacker on the ball then shoots only where the gate
rates its planned shot (the course agent2d's shot planner chose: that target, from the current
state) at >= 0.5; otherwise it goes on as if no safe shot existed (dribble, pass, hold). The hard
kick towards the goal when an opponent can also kick the ball is not gated. ``'none'`` (the
default) is agent2d's own rule.

The features (seed 003 eq. 3.4), in the shooter's own frame (its goal at x = +52.5): the angle
between the shooter's body and the direction to the goalie (radians, signed), the distance from the
ball to the aim point, the distance from the shooter to the goalie, and the goalie's position
relative to the shooter (x, y). ``jaxsoccer.shot_predictor`` records them for every shot.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxsoccer.game import hooks
from jaxsoccer.sim.vecmath import safe_norm, vec_angle, wrap_angle

FEATURES = ("body_to_goalie_angle", "aim_distance", "goalie_distance", "goalie_dx", "goalie_dy")
THRESHOLD = 0.5


def shot_features(shooter_pos, shooter_body, goalie_pos, ball_pos, aim):
    """Eq. 3.4's features (:data:`FEATURES`) of a shot at ``aim`` (all in one frame)."""
    rel = goalie_pos - shooter_pos
    ang = wrap_angle(vec_angle(rel) - shooter_body)
    return jnp.stack([ang, safe_norm(aim - ball_pos), safe_norm(rel), rel[0], rel[1]])


def gate_hook(name: str):
    """The registered shot-gate hook ``name`` (None for 'none'); a clear error otherwise."""
    return hooks.resolve("shot_gate", name, "none", "register_shot_gate")
