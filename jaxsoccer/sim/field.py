"""Pitch geometry and fixed constants of rcssserver / HFO, in metres.

The global (server) frame has its origin at the centre spot, +x towards the goal the offense
attacks (x = +52.5) and +y towards the bottom touch line; angles run from +x towards +y.
The defense sees everything in its own frame, rotated by 180 degrees (``to_team_frame``).
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from jaxsoccer.sim.vecmath import wrap_angle

PITCH_LENGTH = 105.0
PITCH_WIDTH = 68.0
HALF_LENGTH = 52.5
HALF_WIDTH = 34.0
GOAL_WIDTH = 14.02
GOAL_HALF_WIDTH = 7.01
GOAL_DEPTH = 2.44
GOAL_POST_RADIUS = 0.06  # fixed in rcssserver, not a parameter
PENALTY_AREA_LENGTH = 16.5
PENALTY_AREA_HALF_WIDTH = 20.16
GOAL_AREA_LENGTH = 5.5
GOAL_AREA_HALF_WIDTH = 9.16
PENALTY_SPOT_DIST = 11.0
CENTER_CIRCLE_R = 9.15
# HFO's distance normaliser: the diagonal of the half pitch, sqrt(52.5^2 + 68^2) = 85.90838 m (the
# spec's table rounds it to 85.9055; the recorded feature vectors match the exact value).
MAX_HFO_DIST = math.hypot(HALF_LENGTH, 2 * HALF_WIDTH)
# HFO area (ball centre): 0 <= x <= 52.5, |y| <= 34.
HFO_AREA_X = (0.0, HALF_LENGTH)


def goal_post_centres(goal_width=GOAL_WIDTH):
    """The four post centres as a (4, 2) array: (+-(52.5 - 0.06), +-(goal_width/2 + 0.06))."""
    x = HALF_LENGTH - GOAL_POST_RADIUS
    y = jnp.asarray(goal_width) / 2 + GOAL_POST_RADIUS
    return jnp.stack([jnp.stack([x + 0 * y, y]), jnp.stack([x + 0 * y, -y]), jnp.stack([-x + 0 * y, y]), jnp.stack([-x + 0 * y, -y])])


def to_team_frame(xy, side):
    """Global -> own frame: offense (side +1) unchanged, defense (side -1) rotated 180 degrees."""
    return xy * jnp.asarray(side)[..., None]


def angle_to_team_frame(theta, side):
    """Global angle (radians) -> own frame: +pi for the defense, wrapped to [-pi, pi]."""

    return wrap_angle(theta + jnp.where(jnp.asarray(side) < 0, jnp.pi, 0.0))
