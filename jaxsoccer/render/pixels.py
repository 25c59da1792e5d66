"""Pixel observations (seed 002): an 84 x 84 uint8 grayscale image of the attacking half, rendered
in JAX inside the jitted step, batched like everything else.

Mapping: x in [0, 52.5] m -> columns 0..83, y in [-34, 34] m -> rows 0..83 (so a pixel is
0.625 m wide and 0.81 m tall). Levels: background 0, pitch lines and goal 96, defense players 144,
offense players 200, ball 255. Players are filled discs of 1.5 px radius and the ball a 1 px disc
(the paper enlarged players and doubled the ball so that they survive its downsampling of a
rendered monitor image; this renderer draws them directly at that size, so it approximates the
paper's pipeline rather than reproducing its screenshots). Discs are drawn from separable row and
column distance masks (no scatters); the static lines are drawn once in NumPy.

The environment returns the current frame only, ``(A, 84, 84)`` uint8; stacking the last 4
frames (seed 002) is the learner's job, so that a replay buffer can store single frames and
rebuild stacks by index. Every agent sees the same image of the HFO half (it is meant for offense
agents; a defense agent's image is not rotated).
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np

from jaxsoccer.game import spaces
from jaxsoccer.sim import field

H = W = 84
LINE, DEFENSE, OFFENSE, BALL = 96, 144, 200, 255
PLAYER_RADIUS_PX = 1.5
BALL_RADIUS_PX = 1.0
X_SCALE = (W - 1) / field.HALF_LENGTH  # px per metre along x
Y_SCALE = (H - 1) / (2 * field.HALF_WIDTH)


def to_pixels(xy):
    """World metres -> (column, row) floating pixel coordinates."""
    xy = jnp.asarray(xy)
    return jnp.stack([xy[..., 0] * X_SCALE, (xy[..., 1] + field.HALF_WIDTH) * Y_SCALE], -1)


@functools.lru_cache(maxsize=1)
def background() -> np.ndarray:
    """The static lines of the half pitch: touch lines, goal line, half-way line, penalty and goal
    areas, the centre circle's half, the goal mouth (doubled thickness)."""
    img = np.zeros((H, W), np.uint8)

    def col(x):
        return int(round(x * X_SCALE))

    def row(y):
        return int(round((y + field.HALF_WIDTH) * Y_SCALE))

    def hline(y, x0, x1):
        img[row(y), col(x0) : col(x1) + 1] = LINE

    def vline(x, y0, y1):
        img[row(y0) : row(y1) + 1, col(x)] = LINE

    hline(-field.HALF_WIDTH, 0, field.HALF_LENGTH)
    hline(field.HALF_WIDTH, 0, field.HALF_LENGTH)
    vline(0.0, -field.HALF_WIDTH, field.HALF_WIDTH)
    vline(field.HALF_LENGTH, -field.HALF_WIDTH, field.HALF_WIDTH)
    pa_x = field.HALF_LENGTH - field.PENALTY_AREA_LENGTH
    vline(pa_x, -field.PENALTY_AREA_HALF_WIDTH, field.PENALTY_AREA_HALF_WIDTH)
    hline(-field.PENALTY_AREA_HALF_WIDTH, pa_x, field.HALF_LENGTH)
    hline(field.PENALTY_AREA_HALF_WIDTH, pa_x, field.HALF_LENGTH)
    ga_x = field.HALF_LENGTH - field.GOAL_AREA_LENGTH
    vline(ga_x, -field.GOAL_AREA_HALF_WIDTH, field.GOAL_AREA_HALF_WIDTH)
    hline(-field.GOAL_AREA_HALF_WIDTH, ga_x, field.HALF_LENGTH)
    hline(field.GOAL_AREA_HALF_WIDTH, ga_x, field.HALF_LENGTH)
    for a in np.linspace(-np.pi / 2, np.pi / 2, 120):
        x, y = field.CENTER_CIRCLE_R * np.cos(a), field.CENTER_CIRCLE_R * np.sin(a)
        img[row(y), col(x)] = LINE
    # the goal mouth, two pixels thick
    img[row(-field.GOAL_HALF_WIDTH) : row(field.GOAL_HALF_WIDTH) + 1, W - 2 :] = LINE
    return img


def render_frame(ball_pos, pos, enabled, side):
    """One (84, 84) uint8 frame of a world: ``ball_pos`` (2,), ``pos`` (P, 2), ``enabled``, ``side``
    (P,). Discs from separable masks: for each object the squared row and column distances are
    computed separately and combined by an outer sum."""
    rows = jnp.arange(H, dtype=jnp.float32)
    cols = jnp.arange(W, dtype=jnp.float32)
    pp = to_pixels(pos).astype(jnp.float32)  # (P, 2) (col, row)
    dr = (rows[None, :] - pp[:, 1:2]) ** 2  # (P, H)
    dc = (cols[None, :] - pp[:, 0:1]) ** 2  # (P, W)
    disc = (dr[:, :, None] + dc[:, None, :]) <= PLAYER_RADIUS_PX**2  # (P, H, W)
    disc = disc & enabled[:, None, None]
    off = jnp.any(disc & (side > 0)[:, None, None], 0)
    dfn = jnp.any(disc & (side < 0)[:, None, None], 0)
    bp = to_pixels(ball_pos).astype(jnp.float32)
    ball = ((rows[:, None] - bp[1]) ** 2 + (cols[None, :] - bp[0]) ** 2) <= BALL_RADIUS_PX**2
    img = jnp.asarray(background())
    img = jnp.where(dfn, jnp.uint8(DEFENSE), img)
    img = jnp.where(off, jnp.uint8(OFFENSE), img)
    img = jnp.where(ball, jnp.uint8(BALL), img)
    return img


def observe(state, cfg, layout):
    """(A, 84, 84) uint8: the same frame for every controlled agent."""
    w = state.world
    img = render_frame(w.ball_pos, w.pos, w.enabled, jnp.asarray(layout.side))
    return jnp.broadcast_to(img, (layout.num_agents, H, W))


def observation_space(cfg, layout):
    return spaces.Box(0, 255, (layout.num_agents, H, W), dtype=jnp.uint8)
