"""State -> RGB frame rendering of the HFO half pitch, and episode GIF / MP4 export.

    from jaxsoccer.render import render_state, render_episode
    frame = render_state(state, env.layout, status=info["status"])   # (H, W, 3) uint8
    render_episode([frame, ...], "episode.gif")                     # or .mp4 (needs imageio-ffmpeg)

``render_state(state_or_world, layout=None, status=None, text=None, score=None, ball_trail=None,
scale=1.0)`` draws the attacked half (x in [0, 52.5] m to the right, y in [-34, 34] m downwards,
the rcssserver monitor's orientation and the pixel observations' too): mown grass, pitch lines,
the penalty and goal areas, the centre circle's half, the goal with its net and posts; every
enabled player as a disc coloured by team (offense yellow, defense blue, the goalie dark blue,
controlled agents ringed white) with a body-direction needle and its unum, the kickable radius
(player size + kickable margin + ball size, 1.085 m) as a thin circle, the ball (drawn 3x life
size, like the players, so that both stay visible at this scale) with an optional fading trail,
and a status bar: cycle, HFO status (coloured on a terminal status), the score of the episodes
so far (``score=(goals, episodes)``) and free ``text``. Drawing is done on the host with Pillow
at 2x and downsampled (anti-aliased), on single (unbatched) states: index a batch first.

``render_episode(frames, path, fps=10)`` writes a GIF (Pillow, one shared palette that keeps the
drawing's colours exact; no ffmpeg) or an MP4 (needs the ``imageio-ffmpeg`` package) atomically.
"""

from __future__ import annotations

import math
import os
from typing import Optional, Sequence, Tuple

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from jaxsoccer.game.state import GOAL, IN_GAME, STATUS_STRINGS
from jaxsoccer.sim import field
from jaxsoccer.util.files import atomic_path

PX_PER_M = 10.0
MARGIN = 3.0  # metres of grass around the half
BAR = 34  # status bar height (px, at scale 1)
SS = 2  # supersampling factor
GRASS = (46, 125, 50)
GRASS_DARK = (40, 112, 45)
LINE = (238, 238, 238)
NET = (200, 200, 200)
OFFENSE = (250, 200, 30)
DEFENSE = (50, 120, 235)
GOALIE = (20, 45, 140)
AGENT_RING = (255, 255, 255)
BALL = (255, 255, 255)
BAR_BG = (25, 30, 35)
TEXT = (240, 240, 240)
STATUS_COLOURS = {GOAL: (120, 230, 120), IN_GAME: (240, 240, 240)}
TERMINAL = (255, 140, 110)
KICKABLE_R = 0.3 + 0.7 + 0.085  # player_size + kickable_margin + ball_size (rcssserver defaults)
PLAYER_R = 0.65  # drawn about twice life size (0.3 m), inside the kickable circle
BALL_R = 0.085 * 3.5


def frame_size(scale: float = 1.0) -> Tuple[int, int]:
    """``(height, width)`` of the frames :func:`render_state` returns at ``scale``."""
    w = int(round((field.HALF_LENGTH + 2 * MARGIN + field.GOAL_DEPTH) * PX_PER_M))
    h = int(round((2 * field.HALF_WIDTH + 2 * MARGIN) * PX_PER_M)) + BAR
    w += w % 2  # even sizes suit video encoders
    h += h % 2
    return int(round(h * scale)) // 2 * 2, int(round(w * scale)) // 2 * 2


def _font(size):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pragma: no cover - Pillow < 10.1 has only the bitmap font
        return ImageFont.load_default()


_FONTS = {}


def font(size):
    if size not in _FONTS:
        _FONTS[size] = _font(size)
    return _FONTS[size]


def _xy(x, y):
    """World metres -> supersampled pixel coordinates."""
    return ((x + MARGIN) * PX_PER_M * SS, (y + field.HALF_WIDTH + MARGIN) * PX_PER_M * SS)


def _circle(d, x, y, r_m, **kw):
    cx, cy = _xy(x, y)
    r = r_m * PX_PER_M * SS
    d.ellipse([cx - r, cy - r, cx + r, cy + r], **kw)


def _background():
    """The static pitch (supersampled), cached."""
    if "bg" in _CACHE:
        return _CACHE["bg"]
    h, w = frame_size()
    H, W = (h - BAR) * SS, w * SS
    img = Image.new("RGB", (W, H), GRASS)
    d = ImageDraw.Draw(img)
    L, HW = field.HALF_LENGTH, field.HALF_WIDTH
    stripe = 5.25  # ten stripes across the half
    for i in range(int(math.ceil((L + 2 * MARGIN) / stripe)) + 1):
        if i % 2:
            x0 = -MARGIN + i * stripe
            d.rectangle([_xy(x0, -HW - MARGIN), _xy(x0 + stripe, HW + MARGIN)], fill=GRASS_DARK)
    lw = 2 * SS
    half = lw / 2  # Pillow draws outlines inside the box: widen it so that lines centre on the true ones

    def box(x0, y0, x1, y1, **kw):
        (a, b), (c, e) = _xy(x0, y0), _xy(x1, y1)
        d.rectangle([a - half, b - half, c + half, e + half], outline=LINE, width=lw, **kw)

    def arc(cx, cy, r, start, end):
        (a, b), (c, e) = _xy(cx - r, cy - r), _xy(cx + r, cy + r)
        d.arc([a - half, b - half, c + half, e + half], start, end, fill=LINE, width=lw)

    box(0, -HW, L, HW)
    pa = L - field.PENALTY_AREA_LENGTH
    box(pa, -field.PENALTY_AREA_HALF_WIDTH, L, field.PENALTY_AREA_HALF_WIDTH)
    ga = L - field.GOAL_AREA_LENGTH
    box(ga, -field.GOAL_AREA_HALF_WIDTH, L, field.GOAL_AREA_HALF_WIDTH)
    r = field.CENTER_CIRCLE_R
    arc(0, 0, r, -90, 90)
    _circle(d, 0, 0, 0.2, fill=LINE)  # centre and penalty spots: smaller than the (outlined) ball
    _circle(d, L - field.PENALTY_SPOT_DIST, 0, 0.2, fill=LINE)
    # penalty arc: the part of the 9.15 m circle round the spot outside the penalty area
    a = math.degrees(math.acos((field.PENALTY_AREA_LENGTH - field.PENALTY_SPOT_DIST) / r))
    sx = L - field.PENALTY_SPOT_DIST
    arc(sx, 0, r, 180 - a, 180 + a)
    # goal: net hatch, frame and posts
    g0, g1 = _xy(L, -field.GOAL_HALF_WIDTH), _xy(L + field.GOAL_DEPTH, field.GOAL_HALF_WIDTH)
    step = 0.6 * PX_PER_M * SS
    y = g0[1]
    while y <= g1[1]:
        d.line([g0[0], y, g1[0], y], fill=NET, width=1)
        y += step
    x = g0[0]
    while x <= g1[0]:
        d.line([x, g0[1], x, g1[1]], fill=NET, width=1)
        x += step
    box(L, -field.GOAL_HALF_WIDTH, L + field.GOAL_DEPTH, field.GOAL_HALF_WIDTH)
    for sy in (-1, 1):
        _circle(d, L - field.GOAL_POST_RADIUS, sy * (field.GOAL_HALF_WIDTH + field.GOAL_POST_RADIUS), 0.3, fill=LINE)
    _CACHE["bg"] = img
    return img


_CACHE = {}


def render_state(
    state,
    layout=None,
    status: Optional[int] = None,
    text: Optional[str] = None,
    score: Optional[Tuple[int, int]] = None,
    ball_trail: Optional[Sequence] = None,
    scale: float = 1.0,
) -> np.ndarray:
    """One RGB frame ``(H, W, 3)`` uint8 of an ``EnvState`` (or a physics ``World``) of one game.

    ``layout`` marks the controlled agents (white ring); ``status`` an HFO status code for the bar;
    ``score`` ``(goals, episodes)`` so far; ``ball_trail`` earlier ball positions ``(n, 2)`` in
    metres, oldest first; ``scale`` resizes the frame (see :func:`frame_size`).
    """
    world = getattr(state, "world", state)
    pos = np.asarray(world.pos, np.float64)
    if pos.ndim != 2:
        raise ValueError(
            f"render_state draws one game; got player positions of shape {pos.shape} (index a batched state first, e.g. jax.tree.map(lambda x: x[0], state))"
        )
    if not scale > 0:
        raise ValueError(f"scale must be > 0, got {scale}")
    img = _background().copy()
    d = ImageDraw.Draw(img, "RGBA")
    # ball trail
    if ball_trail is not None and len(ball_trail):
        trail = np.asarray(ball_trail, np.float64).reshape(-1, 2)
        n = len(trail)
        for i, (x, y) in enumerate(trail):
            alpha = int(40 + 140 * (i + 1) / n)
            _circle(d, x, y, BALL_R * 0.6, fill=(255, 255, 255, alpha))
    body = np.asarray(world.body, np.float64)
    en = np.asarray(world.enabled).astype(bool)
    side = np.asarray(world.side)
    unum = np.asarray(world.unum)
    goalie = np.asarray(world.goalie).astype(bool)
    agents = set(layout.agent_slots) if layout is not None else set()
    f_unum = font(12 * SS)
    for i in range(pos.shape[0]):
        if not en[i]:
            continue
        x, y = pos[i]
        _circle(d, x, y, KICKABLE_R, outline=(255, 255, 255, 150), width=SS)
    for i in range(pos.shape[0]):
        if not en[i]:
            continue
        x, y = pos[i]
        col = (GOALIE if goalie[i] else DEFENSE) if side[i] < 0 else OFFENSE
        is_agent = i in agents
        _circle(d, x, y, PLAYER_R + (0.2 if is_agent else 0.1), fill=AGENT_RING if is_agent else (20, 20, 20))
        _circle(d, x, y, PLAYER_R, fill=col)
        cx, cy = _xy(x, y)
        r = PLAYER_R * PX_PER_M * SS
        ex, ey = cx + 1.9 * r * math.cos(body[i]), cy + 1.9 * r * math.sin(body[i])
        d.line([cx, cy, ex, ey], fill=(15, 15, 15), width=2 * SS)
        label = str(int(unum[i]))
        rk = KICKABLE_R * PX_PER_M * SS
        tx, ty = cx + 0.75 * rk, cy - 0.75 * rk - 13 * SS
        d.text((tx + SS, ty + SS), label, fill=(0, 0, 0, 160), font=f_unum)
        d.text((tx, ty), label, fill=TEXT, font=f_unum)
    bx, by = np.asarray(world.ball_pos, np.float64)
    _circle(d, bx, by, BALL_R + 0.08, fill=(0, 0, 0))
    _circle(d, bx, by, BALL_R, fill=BALL)
    h, w = frame_size()
    img = img.resize((w, h - BAR), Image.LANCZOS)
    out = Image.new("RGB", (w, h), BAR_BG)
    out.paste(img, (0, 0))
    d = ImageDraw.Draw(out)
    f = font(14)
    cycle = int(np.asarray(world.cycle))
    x = 8
    if hasattr(state, "trials") and hasattr(state, "trial_time"):
        left = f"trial {int(np.asarray(state.trials))}  cycle {int(np.asarray(state.trial_time))}"
    else:
        left = f"cycle {cycle}"
    d.text((x, h - BAR + 9), left, fill=TEXT, font=f)
    x += int(d.textlength(left, font=f)) + 14
    if status is not None:
        s = int(status)
        if not 0 <= s < len(STATUS_STRINGS):
            raise ValueError(f"status {s} is not an HFO status code (0..{len(STATUS_STRINGS) - 1})")
        label = STATUS_STRINGS[s]
        d.text((x, h - BAR + 9), label, fill=STATUS_COLOURS.get(s, TERMINAL), font=f)
        x += int(d.textlength(label, font=f)) + 14
    if score is not None:
        goals, eps = int(score[0]), int(score[1])
        label = f"goals {goals}/{eps}"
        d.text((x, h - BAR + 9), label, fill=TEXT, font=f)
        x += int(d.textlength(label, font=f)) + 14
    if text:
        d.text((x, h - BAR + 9), str(text), fill=(200, 200, 200), font=f)
    res = np.asarray(out)
    if scale != 1.0:
        hs, ws = frame_size(scale)
        res = np.asarray(out.resize((ws, hs), Image.LANCZOS))
    return res


KEY_COLOURS = (
    GRASS,
    GRASS_DARK,
    LINE,
    NET,
    OFFENSE,
    DEFENSE,
    GOALIE,
    AGENT_RING,
    BAR_BG,
    TEXT,
    TERMINAL,
    STATUS_COLOURS[GOAL],
    (0, 0, 0),
    (15, 15, 15),
    (200, 200, 200),
)


def gif_palette(frames: Sequence[np.ndarray]):
    """One 256-colour palette for a whole GIF: the drawing's own colours exactly (team colours,
    lines, grass, text), the rest adapted to a sample of the frames (their anti-aliased edges).
    A per-frame adaptive palette, dominated by the greens of the grass, shifts the team colours."""
    idx = np.linspace(0, len(frames) - 1, min(len(frames), 8)).round().astype(int)
    sample = Image.fromarray(np.concatenate([frames[i] for i in idx], 0))
    n_key = len(KEY_COLOURS)
    adaptive = sample.quantize(colors=256 - n_key, method=Image.Quantize.MEDIANCUT).getpalette()[: 3 * (256 - n_key)]
    pal = [c for rgb in KEY_COLOURS for c in rgb] + adaptive
    pal += [0] * (768 - len(pal))
    img = Image.new("P", (1, 1))
    img.putpalette(pal)
    return img


def _write_gif(path: str, frames: Sequence[np.ndarray], fps: float) -> None:
    pal = gif_palette(frames)
    ims = [Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE) for f in frames]
    # duration in milliseconds per frame; loop forever; identical consecutive frames are merged
    ims[0].save(path, format="GIF", save_all=True, append_images=ims[1:], duration=1000.0 / fps, loop=0)


def render_episode(frames: Sequence[np.ndarray], path: str, fps: int = 10) -> str:
    """Write RGB frames (``(H, W, 3)`` uint8, all the same size) to ``path``: ``.gif`` through
    Pillow (no ffmpeg needed; see :func:`gif_palette`), ``.mp4`` through imageio-ffmpeg. Written
    to a temporary file in the same folder and renamed, so an interrupted export never leaves a
    half-written file."""
    frames = list(frames)
    if not frames:
        raise ValueError("render_episode needs at least one frame")
    shapes = {np.shape(f) for f in frames}
    if len(shapes) != 1 or len(next(iter(shapes))) != 3 or next(iter(shapes))[2] != 3:
        raise ValueError(f"frames must all be (H, W, 3) RGB arrays of one size, got shapes {sorted(shapes)}")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".gif", ".mp4"):
        raise ValueError(f"unsupported video format {ext!r} for {path}; use .gif or .mp4")
    frames = [np.ascontiguousarray(f, dtype=np.uint8) for f in frames]
    with atomic_path(path, suffix=ext) as tmp:
        if ext == ".gif":
            _write_gif(tmp, frames, fps)
        else:
            try:
                import imageio.v2 as imageio  # lazy: .mp4 needs the optional imageio-ffmpeg

                imageio.mimsave(tmp, frames, format="FFMPEG", fps=fps, macro_block_size=1)
            except (ImportError, ValueError, RuntimeError) as e:
                raise ValueError(f"writing {path} needs the imageio-ffmpeg package (pip install imageio-ffmpeg), or write a .gif: {e}") from None
    return path
