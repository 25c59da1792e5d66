"""The scripted defenders' decision module seen from the HFO layer: what a defender "sees" when
it decides (its features) and the deployed modules (``EnvConfig.defense_module``).

Features of a field defender (``defender_features``, ``12 + 6T + 3O + 8`` values): HFO's
high-level feature vector of that defender (``feature_sets.high_level`` in the defense's own frame,
hfo.md section 2; its last-action flag is always +1, as a scripted player has no failed HFO
action), then the ball holder's position relative to the defender (own frame, metres / 20) and its
velocity (own frame, m/cycle), then the ball's and the defender's own velocities (own frame,
m/cycle). The ball holder is the offense player nearest to the ball. The two velocities are our
addition to seed 000's list: HFO's high-level set has neither, and the expert's intercept decision
depends on who reaches the moving ball first (its intercept table).

The decisions themselves are :mod:`jaxsoccer.behaviours.defence_module`'s; a deployed module is a
hook of ``game.hooks`` (``register_defense_module``) called once per defender and cycle.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxsoccer.game import hooks
from jaxsoccer.game.feature_sets import high_level
from jaxsoccer.sim.vecmath import safe_norm

HOLDER_SCALE = 20.0  # metres per unit of the holder's relative position


def feature_count(layout) -> int:
    """Length of :func:`defender_features` for a defender of ``layout``."""
    n_def = len(layout.defense_slots)
    return 12 + 6 * (n_def - 1) + 3 * len(layout.offense_slots) + 8


def feature_names(layout) -> tuple:
    """Names of the :func:`defender_features` entries (HFO's high-level order, then the holder's)."""
    T, O = len(layout.defense_slots) - 1, len(layout.offense_slots)
    head = ["x", "y", "body", "ball_x", "ball_y", "kickable", "goal_dist", "goal_dir", "goal_open", "opp_dist"]
    mates = [f"mate{k}_goal_open" for k in range(T)] + [f"mate{k}_opp_dist" for k in range(T)] + [f"mate{k}_pass_open" for k in range(T)]
    mates += [f"mate{k}_{c}" for k in range(T) for c in ("x", "y", "unum")]
    opps = [f"opp{k}_{c}" for k in range(O) for c in ("x", "y", "unum")]
    tail = ["last_action", "stamina", "holder_dx", "holder_dy", "holder_vx", "holder_vy", "ball_vx", "ball_vy", "self_vx", "self_vy"]
    return tuple(head + mates + opps + tail)


def defender_features(world, layout, slot):
    """The features of defender ``slot`` (a Python int or a traced int32) in ``world``; see the module docstring."""
    hl = high_level(world, layout, slot, True, team=-1)
    off = jnp.asarray(np.array(layout.offense_slots, np.int32))
    d = jnp.where(world.enabled[off], safe_norm(world.pos[off] - world.ball_pos), jnp.inf)
    h = off[jnp.argmin(d)]
    rel = -(world.pos[h] - world.pos[slot]) / HOLDER_SCALE  # the defense's frame: rotated by 180 degrees
    vel = -world.vel[h]
    return jnp.concatenate([hl, rel.astype(hl.dtype), vel.astype(hl.dtype), -world.ball_vel.astype(hl.dtype), -world.vel[slot].astype(hl.dtype)])


def module_hook(name: str):
    """The registered defense-module hook ``name`` (None for 'expert'); a clear error otherwise."""
    return hooks.resolve("defense_module", name, "expert", "register_defense_module")
