"""State -> RGB frame rendering of the HFO half pitch, and episode GIF / MP4 export.

``render_state(state_or_world, layout=None, status=None, text=None) -> (H, W, 3) uint8`` draws the
pitch lines, the goal, every enabled player as a disc coloured by team (offense yellow, defense
blue, the goalie darker, controlled agents ringed white) with a body-direction tick and its unum,
the ball, the kickable radius around each player, and a status line (cycle, HFO status, score).
NumPy / Pillow on the host; use it on single (unbatched) states. ``render_episode(frames, path)``
writes a GIF (Pillow through imageio, no ffmpeg needed) or an MP4 (needs imageio-ffmpeg).
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from jaxsoccer import field
from jaxsoccer.state import STATUS_STRINGS

PX_PER_M = 8.0
MARGIN = 4.0  # metres of grass around the half
GRASS = (34, 110, 44)
LINE = (235, 235, 235)
OFFENSE = (240, 200, 30)
DEFENSE = (40, 110, 230)
GOALIE = (20, 50, 150)
BALL = (255, 255, 255)
TEXT = (255, 255, 255)


def _xy(x, y):
    return ((x + MARGIN) * PX_PER_M, (y + field.HALF_WIDTH + MARGIN) * PX_PER_M)


def render_state(state, layout=None, status: Optional[int] = None, text: Optional[str] = None, scale: float = 1.0) -> np.ndarray:
    """One RGB frame of an ``EnvState`` (or a physics ``World``) of a single game."""
    from PIL import Image, ImageDraw

    world = getattr(state, "world", state)
    W = int((field.HALF_LENGTH + 2 * MARGIN + 3) * PX_PER_M)
    H = int((2 * field.HALF_WIDTH + 2 * MARGIN) * PX_PER_M) + 18
    img = Image.new("RGB", (W, H), GRASS)
    d = ImageDraw.Draw(img)
    L, HW = field.HALF_LENGTH, field.HALF_WIDTH
    d.rectangle([_xy(0, -HW), _xy(L, HW)], outline=LINE, width=2)
    pa = L - field.PENALTY_AREA_LENGTH
    d.rectangle([_xy(pa, -field.PENALTY_AREA_HALF_WIDTH), _xy(L, field.PENALTY_AREA_HALF_WIDTH)], outline=LINE, width=1)
    ga = L - field.GOAL_AREA_LENGTH
    d.rectangle([_xy(ga, -field.GOAL_AREA_HALF_WIDTH), _xy(L, field.GOAL_AREA_HALF_WIDTH)], outline=LINE, width=1)
    r = field.CENTER_CIRCLE_R
    d.arc([_xy(-r, -r), _xy(r, r)], -90, 90, fill=LINE, width=1)
    d.rectangle([_xy(L, -field.GOAL_HALF_WIDTH), _xy(L + field.GOAL_DEPTH, field.GOAL_HALF_WIDTH)], outline=LINE, width=2)
    for sy in (-1, 1):
        cx, cy = _xy(L - field.GOAL_POST_RADIUS, sy * (field.GOAL_HALF_WIDTH + field.GOAL_POST_RADIUS))
        d.ellipse([cx - 2, cy - 2, cx + 2, cy + 2], fill=LINE)
    pos = np.asarray(world.pos, np.float64)
    body = np.asarray(world.body, np.float64)
    en = np.asarray(world.enabled)
    side = np.asarray(world.side)
    unum = np.asarray(world.unum)
    goalie = np.asarray(world.goalie)
    agents = set(layout.agent_slots) if layout is not None else set()
    kick_r = 1.085 * PX_PER_M
    pr = 0.3 * PX_PER_M * 2.2  # drawn larger than life so that players stay visible
    for i in range(pos.shape[0]):
        if not en[i]:
            continue
        cx, cy = _xy(*pos[i])
        d.ellipse([cx - kick_r, cy - kick_r, cx + kick_r, cy + kick_r], outline=(200, 200, 200))
        col = (GOALIE if goalie[i] else DEFENSE) if side[i] < 0 else OFFENSE
        d.ellipse([cx - pr, cy - pr, cx + pr, cy + pr], fill=col, outline=(255, 255, 255) if i in agents else (0, 0, 0), width=2 if i in agents else 1)
        ex, ey = cx + 1.6 * pr * math.cos(body[i]), cy + 1.6 * pr * math.sin(body[i])
        d.line([cx, cy, ex, ey], fill=(0, 0, 0), width=2)
        d.text((cx + pr + 1, cy - pr - 9), str(int(unum[i])), fill=TEXT)
    bx, by = _xy(*np.asarray(world.ball_pos, np.float64))
    br = 0.085 * PX_PER_M * 3
    d.ellipse([bx - br, by - br, bx + br, by + br], fill=BALL, outline=(0, 0, 0))
    cycle = int(np.asarray(world.cycle))
    line = f"cycle {cycle}"
    if status is not None:
        line += f"  {STATUS_STRINGS[int(status)]}"
    if text:
        line += f"  {text}"
    d.text((4, H - 15), line, fill=TEXT)
    out = np.asarray(img)
    if scale != 1.0:
        out = np.asarray(img.resize((int(W * scale), int(H * scale))))
    return out


def render_episode(frames: Sequence[np.ndarray], path: str, fps: int = 10) -> str:
    """Write RGB frames to ``path`` (.gif via Pillow; .mp4 needs imageio-ffmpeg). Written to a
    temporary name first and renamed, so an interrupted export never leaves a half file."""
    import os

    import imageio.v2 as imageio

    if not frames:
        raise ValueError("render_episode needs at least one frame")
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".gif", ".mp4"):
        raise ValueError(f"unsupported video format {ext!r}; use .gif or .mp4")
    tmp = path + ".tmp" + ext
    if ext == ".gif":
        imageio.mimsave(tmp, list(frames), format="GIF", duration=1.0 / fps, loop=0)
    else:
        imageio.mimsave(tmp, list(frames), fps=fps)
    os.replace(tmp, path)
    return path
