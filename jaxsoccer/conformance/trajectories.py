"""Trajectory conformance: replay the physics cases recorded from the real HFO server and judge
how far jaxsoccer is from them.

Trajectory cases (``*.json``, format in ``shared/conformance/README.md``) are judged as that README's
"How to judge a replay" says:

* **one-step errors** (the pass criterion): from every recorded frame t apply the body commands of
  cycle t and compare with frame t + 1; PASS when the largest errors stay within 2e-4 m
  (position, per component), 2e-4 m/cycle (velocity, per component) and 0.01 degree (body angle).
  A turn divides its moment by 1 + inertia_moment * |v| with |v| rebuilt from velocities rounded to
  1e-4, which alone moves a large turn at low speed by up to ~0.03 degree; so for a player that
  turns in the step the angle tolerance is widened by that propagated rounding bound (the raw
  largest angle error is reported as well);
* **free-running errors**: replay the whole command list from ``frames[0]`` (restarting from the
  recorded frame after a trial reset or an unknown scripted command) and compare every frame; also
  from a start position refined with the rounding intervals of the frames before the first
  contact (spec 13). Reported beside the one-step figures, not part of PASS.

Hidden state is rebuilt from the record: tackle countdowns from ``counts.tackle``, catch bans from
the catch commands, tackle / catch outcomes and the catch-time collision from the next frame's
``state_hex``. The step into a reset frame is not compared, nor a scripted player whose command of
that step is unknown (nor what it collided with).

Feature cases (``features/*.jsonl``) are judged by :mod:`jaxsoccer.conformance.features` when that
module is available; otherwise they are reported as skipped. All replays run in float64.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from typing import Optional

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.conformance.precision import x64
from jaxsoccer.physics import PhysicsParams

POS_TOL = 2e-4  # m
VEL_TOL = 2e-4  # m/cycle
ANG_TOL = 0.01  # degree
FREE_KICK_EXPECT = 1e-3  # m, free-running with a kick or contact
FREE_PLAIN_EXPECT = 2e-4  # m, free-running without
ROUND_HALF = 5e-5  # half the recording's 1e-4 quantisation

TERMINAL_MSGS = ("GOAL", "CAPTURED_BY_DEFENSE", "OUT_OF_BOUNDS", "OUT_OF_TIME")
BODY_COUNTERS = ("kick", "dash", "turn", "catch", "move", "tackle")


# ----------------------------------------------------------------------------------- parsing


_CMD_RE = re.compile(r"^\((\w+)((?:\s+[^\s()]+)*)\)$")


def parse_body_cmd(text):
    """Server body command text -> (kind, power, angle, foul); ``None`` -> no body command.

    ``(dash P [D])``, ``(turn M)``, ``(kick P D)``, ``(tackle D [on|off])``, ``(catch D)``;
    ``(move X Y)`` is a teleport that the server refuses during play_on, so it replays as none.
    """

    if text is None:
        return ph.NONE, 0.0, 0.0, False
    m = _CMD_RE.match(text.strip())
    if not m:
        raise ValueError(f"cannot parse server body command {text!r}")
    name, rest = m.group(1), m.group(2).split()
    nums = []
    flags = []
    for tok in rest:
        try:
            nums.append(float(tok))
        except ValueError:
            flags.append(tok)
    if name == "dash":
        return ph.DASH, nums[0], (nums[1] if len(nums) > 1 else 0.0), False
    if name == "turn":
        return ph.TURN, 0.0, nums[0], False
    if name == "kick":
        return ph.KICK, nums[0], (nums[1] if len(nums) > 1 else 0.0), False
    if name == "tackle":
        return ph.TACKLE, 0.0, nums[0], ("on" in flags or "true" in flags)
    if name == "catch":
        return ph.CATCH, 0.0, nums[0], False
    if name == "move":
        return ph.NONE, 0.0, 0.0, False
    raise ValueError(f"unknown server body command {text!r}; expected dash, turn, kick, tackle, catch or move")


def _frame_players(frame, case):
    """The per-player records of a frame as a list with side / unum / goalie (both layouts)."""
    if "players" in frame:
        return frame["players"]
    p = dict(frame["player"])
    p.setdefault("side", "l")
    p.setdefault("unum", case.get("agent_unum", 11))
    p.setdefault("goalie", False)
    return [p]


def _flags(p):
    return int(p.get("state_hex", "0x1"), 16)


@dataclasses.dataclass
class Case:
    name: str
    path: str
    raw: dict
    slots: list  # [(side, unum)] in slot order
    goalie: list
    agents: set  # {(side, unum)} controlled by a recorded agent
    frames: list
    cmds: dict  # cycle -> {(side, unum): body cmd text or None}
    reset_frames: set  # cycles of frames placed by a trial reset


def _params_from_case(raw):
    fields = {f.name for f in dataclasses.fields(PhysicsParams)}
    over = {}
    prm = raw.get("params", {})
    for src in (prm.get("server_param", {}), prm.get("player_type", {})):
        for k, v in src.items():
            if k in fields and isinstance(v, (int, float)) and not isinstance(v, bool):
                over[k] = float(v)
    sp = prm.get("server_param", {})
    if sp.get("wind_none"):
        over["wind_force"] = 0.0
        over["wind_rand"] = 0.0
    return PhysicsParams(**over)


def load_case(path) -> Case:
    with open(path) as f:
        raw = json.load(f)
    frames = raw["frames"]
    seen = {}
    for fr in frames:
        for p in _frame_players(fr, raw):
            seen[(p["side"], int(p["unum"]))] = bool(p.get("goalie", False))
    slots = sorted(seen, key=lambda su: (su[0] != "l", su[1]))
    agents = set()
    for a in raw.get("agents", []) or []:
        agents.add((a["side"], int(a["unum"])))
    if not agents and "player" in frames[0]:
        agents.add(("l", int(raw.get("agent_unum", 11))))
    cmds = {}
    for lst in (raw.get("commands", []), raw.get("npc_commands", []) or []):
        for c in lst:
            who = (c.get("side", "l"), int(c.get("unum", raw.get("agent_unum", 11))))
            cmds.setdefault(int(c["cycle"]), {})[who] = c.get("server_body_cmd")
    resets = _find_resets(raw, frames)
    return Case(
        name=raw.get("case", os.path.splitext(os.path.basename(path))[0]),
        path=path,
        raw=raw,
        slots=slots,
        goalie=[seen[s] for s in slots],
        agents=agents,
        frames=frames,
        cmds=cmds,
        reset_frames=resets,
    )


def _find_resets(raw, frames):
    """Cycles of reset frames: after a terminal referee message (cycle E -> frame E+1), frames whose
    messages announce a new trial, and (without messages) discontinuities: all velocities exactly 0
    with a jump no single step can make."""
    resets = set()
    msgs = raw.get("referee_msgs_in_range") or {}
    for cyc, lst in msgs.items():
        c = int(cyc)
        text = " ".join(lst)
        if any(t in text for t in TERMINAL_MSGS):
            resets.add(c + 1)
        if "before_kick_off" in text:
            resets.add(c)
    end_msgs = raw.get("episode_end_msgs") or []
    if not msgs and raw.get("episode_end_cycle") is not None and any(any(t in m for t in TERMINAL_MSGS) for m in end_msgs):
        resets.add(int(raw["episode_end_cycle"]) + 1)
    for a, b in zip(frames[:-1], frames[1:]):
        pa, pb = _frame_players(a, raw), _frame_players(b, raw)
        all_zero = b["ball"]["vx"] == 0 and b["ball"]["vy"] == 0 and all(p["vx"] == 0 and p["vy"] == 0 for p in pb)
        if not all_zero:
            continue
        jump = math.hypot(b["ball"]["x"] - a["ball"]["x"], b["ball"]["y"] - a["ball"]["y"]) > 3.0 + 0.5
        ia = {(p["side"], int(p["unum"])): p for p in pa}
        for p in pb:
            q = ia.get((p["side"], int(p["unum"])))
            if q is not None and math.hypot(p["x"] - q["x"], p["y"] - q["y"]) > 1.05 + 0.5:
                jump = True
        if jump:
            resets.add(int(b["cycle"]))
    return resets


# -------------------------------------------------------------------------------- rebuilding


def _hidden_state(case: Case):
    """Per frame cycle s and slot: (tackle countdown, catch ban) rebuilt from counts and commands."""
    tackles = {}  # slot -> list of cycles t with a tackle executed
    catches = {}  # slot -> list of cycles with a catch command that started a ban
    frames = case.frames
    for a, b in zip(frames[:-1], frames[1:]):
        ia = {(p["side"], int(p["unum"])): p for p in _frame_players(a, case.raw)}
        for p in _frame_players(b, case.raw):
            key = (p["side"], int(p["unum"]))
            q = ia.get(key)
            if q is None or "counts" not in p or "counts" not in q:
                continue
            if p["counts"].get("tackle", 0) > q["counts"].get("tackle", 0):
                tackles.setdefault(key, []).append(int(a["cycle"]))
    ban_len = 5
    for cyc in sorted(case.cmds):
        for who, txt in case.cmds[cyc].items():
            if txt and txt.strip().startswith("(catch"):
                prev = catches.get(who, [])
                if prev and cyc - prev[-1] < ban_len:
                    continue  # refused: ban still running, no restart
                catches.setdefault(who, []).append(cyc)
    hidden = {}
    for fr in frames:
        s = int(fr["cycle"])
        row = {}
        for key in case.slots:
            tc = max([max(0, 10 - (s - t)) for t in tackles.get(key, []) if t < s] or [0])
            cb = max([max(0, ban_len - (s - t)) for t in catches.get(key, []) if t < s] or [0])
            row[key] = (tc, cb)
        hidden[s] = row
    return hidden


def _world_from_frame(case: Case, frame, hidden_row, params, dtype):
    P = len(case.slots)
    recs = {(p["side"], int(p["unum"])): p for p in _frame_players(frame, case.raw)}
    pos = np.zeros((P, 2))
    vel = np.zeros((P, 2))
    body = np.zeros(P)
    stamina = np.full(P, 8000.0)
    effort = np.ones(P)
    recovery = np.ones(P)
    enabled = np.zeros(P, bool)
    tc = np.zeros(P, np.int32)
    cb = np.zeros(P, np.int32)
    for i, key in enumerate(case.slots):
        p = recs.get(key)
        if p is None:
            continue
        enabled[i] = True
        pos[i] = (p["x"], p["y"])
        vel[i] = (p["vx"], p["vy"])
        body[i] = math.radians(p["body_deg"])
        stamina[i] = p.get("stamina", 8000.0)
        effort[i] = p.get("effort", 1.0)
        recovery[i] = p.get("recovery", 1.0)
        tc[i], cb[i] = hidden_row.get(key, (0, 0))
    w = ph.new_world(
        P,
        side=np.array([1 if s == "l" else -1 for s, _ in case.slots], np.int32),
        unum=np.array([u for _, u in case.slots], np.int32),
        goalie=np.array(case.goalie, bool),
        enabled=enabled,
        params=params,
        dtype=dtype,
    )
    b = frame["ball"]
    return w.replace(
        ball_pos=jnp.asarray([b["x"], b["y"]], dtype),
        ball_vel=jnp.asarray([b["vx"], b["vy"]], dtype),
        pos=jnp.asarray(pos, dtype),
        vel=jnp.asarray(vel, dtype),
        body=jnp.asarray(body, dtype),
        stamina=jnp.asarray(stamina, dtype),
        effort=jnp.asarray(effort, dtype),
        recovery=jnp.asarray(recovery, dtype),
        tackle_cycles=jnp.asarray(tc),
        catch_ban=jnp.asarray(cb),
        cycle=jnp.asarray(int(frame["cycle"]), jnp.int32),
    )


def _commands_for(case: Case, cycle, next_frame, dtype):
    """Commands of ``cycle`` for every slot plus the outcome overrides read from the next frame,
    and the set of scripted slots whose command is unknown."""

    P = len(case.slots)
    listed = case.cmds.get(cycle, {})
    kind = np.zeros(P, np.int32)
    power = np.zeros(P)
    angle = np.zeros(P)
    foul = np.zeros(P, bool)
    t_out = np.full(P, -1, np.int32)
    c_out = np.full(P, -1, np.int32)
    c_col = np.full(P, -1, np.int32)
    nxt = {(p["side"], int(p["unum"])): p for p in _frame_players(next_frame, case.raw)} if next_frame else {}
    for i, key in enumerate(case.slots):
        if key in listed:
            kind[i], power[i], angle[i], foul[i] = parse_body_cmd(listed[key])
        q = nxt.get(key)
        if q is None:
            continue
        fl = _flags(q)
        if kind[i] == ph.TACKLE:
            if fl & 0x1000 and not fl & 0x2000:
                t_out[i] = 1
            elif fl & 0x2000:
                t_out[i] = 0
        if kind[i] == ph.CATCH and fl & 0x10:
            c_out[i] = 0 if fl & 0x20 else 1
            if c_out[i] == 1 and not fl & 0x400:
                c_col[i] = 0
    cmd = ph.Commands.make(kind, power, angle, foul=foul, tackle_outcome=t_out, catch_outcome=c_out, catch_collision=c_col, dtype=dtype)
    return cmd


def _unknown_slots(case: Case, frame, next_frame):
    """Scripted slots whose body-command counters rose without a listed command (spec README)."""
    listed = case.cmds.get(int(frame["cycle"]), {})
    cur = {(p["side"], int(p["unum"])): p for p in _frame_players(frame, case.raw)}
    out = set()
    for p in _frame_players(next_frame, case.raw):
        key = (p["side"], int(p["unum"]))
        q = cur.get(key)
        if key in case.agents or key in listed or q is None or "counts" not in p or "counts" not in q:
            continue
        if any(p["counts"].get(c, 0) > q["counts"].get(c, 0) for c in BODY_COUNTERS):
            out.add(key)
    return out


def _excluded(case: Case, unknown, next_frame):
    """Slots (and 'ball') left out of a one-step comparison because of unknown commands: the
    unknown players and whatever they collided with in that step (recorded collision bits)."""
    if not unknown:
        return set()
    nxt = {(p["side"], int(p["unum"])): p for p in _frame_players(next_frame, case.raw)}
    ex = set(unknown)
    for k in unknown:
        pk = nxt.get(k)
        if pk is None:
            continue
        fk = _flags(pk)
        if fk & 0x400:
            ex.add("ball")
        if fk & 0x800:
            for key, p in nxt.items():
                if key != k and _flags(p) & 0x800 and math.hypot(p["x"] - pk["x"], p["y"] - pk["y"]) < 0.6 + 0.2:
                    ex.add(key)
    return ex


def _turn_allowance(case: Case, world, cmd, params):
    """Per slot: how far (degrees) a turn's result can move because the recorded speed it divides
    by is rounded. A turn rotates by m / (1 + inertia * |v|); |v| rebuilt from components rounded to
    1e-4 is off by up to 7.1e-5, so the turn is uncertain by m * inertia * 7.1e-5 / (1 + inertia |v|)^2
    (up to 0.03 degree for a 90-degree turn at low speed: more than the 0.01-degree tolerance)."""

    kind = np.asarray(cmd.kind)
    frozen = np.asarray(world.tackle_cycles) > 0
    m = np.radians(np.clip(np.asarray(cmd.angle), params.minmoment, params.maxmoment))
    speed = np.linalg.norm(np.asarray(world.vel), axis=-1)
    inertia = np.broadcast_to(np.asarray(params.inertia_moment, np.float64), speed.shape)
    dv = math.sqrt(2) * ROUND_HALF
    allow = np.abs(m) * inertia * dv / np.maximum(1 + inertia * (speed - dv), 1e-9) ** 2
    return np.where((kind == ph.TURN) & ~frozen, np.degrees(allow), 0.0)


def _errors(case: Case, world, frame, exclude=(), ang_allow=None):
    """Largest per-component position / velocity errors and body-angle error (degrees), and the
    largest body-angle error beyond the per-slot allowance ``ang_allow``."""
    recs = {(p["side"], int(p["unum"])): p for p in _frame_players(frame, case.raw)}
    pos = np.asarray(world.pos)
    vel = np.asarray(world.vel)
    body = np.asarray(world.body)
    ep = ev = ea = ex = 0.0
    if "ball" not in exclude:
        b = frame["ball"]
        bp, bv = np.asarray(world.ball_pos), np.asarray(world.ball_vel)
        ep = max(abs(bp[0] - b["x"]), abs(bp[1] - b["y"]))
        ev = max(abs(bv[0] - b["vx"]), abs(bv[1] - b["vy"]))
    for i, key in enumerate(case.slots):
        p = recs.get(key)
        if p is None or key in exclude:
            continue
        ep = max(ep, abs(pos[i, 0] - p["x"]), abs(pos[i, 1] - p["y"]))
        ev = max(ev, abs(vel[i, 0] - p["vx"]), abs(vel[i, 1] - p["vy"]))
        d = abs((math.degrees(body[i]) - p["body_deg"] + 180.0) % 360.0 - 180.0)
        ea = max(ea, d)
        ex = max(ex, d - (0.0 if ang_allow is None else float(ang_allow[i])))
    return ep, ev, ea, ex


def _has_contact(case: Case):
    """Whether any kick or collision happens (then free-running errors may reach ~1e-3 m)."""
    for fr in case.frames:
        for p in _frame_players(fr, case.raw):
            if _flags(p) & (0x2 | 0x400 | 0x800 | 0x1000 | 0x10000):
                return True
    return False


def _refine_start(case: Case, params, dtype, step_fn):
    """Estimate the unrounded start positions (spec 13): until an object's first contact (kick,
    collision, tackle, catch) its motion does not depend on where it is, so every rounded frame up
    to then bounds the same constant offset; take the middle of the intersected intervals."""

    hidden = _hidden_state(case)
    frames = case.frames
    w = _world_from_frame(case, frames[0], hidden[int(frames[0]["cycle"])], params, dtype)
    start = w
    P = len(case.slots)
    lo = np.full((P + 1, 2), -ROUND_HALF)
    hi = np.full((P + 1, 2), ROUND_HALF)
    active = np.ones(P + 1, bool)
    for t in range(len(frames) - 1):
        nf = frames[t + 1]
        if int(nf["cycle"]) in case.reset_frames:
            break
        w = step_fn(w, _commands_for(case, int(frames[t]["cycle"]), nf, dtype))
        recs = {(p["side"], int(p["unum"])): p for p in _frame_players(nf, case.raw)}
        contact_ball = False
        for i, key in enumerate(case.slots):
            p = recs.get(key)
            if p is None:
                active[i + 1] = False
                continue
            fl = _flags(p)
            if fl & (0x2 | 0x400 | 0x800 | 0x1000 | 0x10 | 0x10000):
                active[i + 1] = False
                contact_ball |= bool(fl & (0x2 | 0x400 | 0x1000 | 0x10))
        if contact_ball:
            active[0] = False
        if not active.any():
            break
        sim = np.concatenate([np.asarray(w.ball_pos)[None], np.asarray(w.pos)], 0)
        rec = np.zeros_like(sim)
        rec[0] = (nf["ball"]["x"], nf["ball"]["y"])
        for i, key in enumerate(case.slots):
            p = recs.get(key)
            if p is not None:
                rec[i + 1] = (p["x"], p["y"])
        off = rec - sim
        nlo = np.maximum(lo, off - ROUND_HALF)
        nhi = np.minimum(hi, off + ROUND_HALF)
        ok = active[:, None] & (nlo <= nhi)
        lo = np.where(ok, nlo, lo)
        hi = np.where(ok, nhi, hi)
    delta = (lo + hi) / 2
    return start.replace(
        ball_pos=start.ball_pos + jnp.asarray(delta[0], dtype),
        pos=start.pos + jnp.asarray(delta[1:], dtype),
    )


@dataclasses.dataclass
class TrajectoryReport:
    case: str
    steps: int
    skipped_steps: int
    excluded_players: int
    one_step_pos: float
    one_step_vel: float
    one_step_ang: float
    one_step_ang_beyond_rounding: float
    free_pos: float
    free_vel: float
    free_ang: float
    refined_free_pos: float
    has_contact: bool
    passed: bool
    worst_step: Optional[int]

    @property
    def free_expect(self):
        return FREE_KICK_EXPECT if self.has_contact else FREE_PLAIN_EXPECT


def judge_trajectory(path) -> TrajectoryReport:
    """Replay one trajectory case in float64 and return its report."""
    with x64():
        case = load_case(path)
        params = _params_from_case(case.raw)
        dtype = jnp.float64
        step_fn = jax.jit(lambda w, c: ph.step(w, c, params))
        hidden = _hidden_state(case)
        frames = case.frames
        worst = (0.0, None)
        e1 = [0.0, 0.0, 0.0]
        ang_excess = 0.0
        skipped = 0
        n_excl = 0
        steps = 0
        for t in range(len(frames) - 1):
            fr, nf = frames[t], frames[t + 1]
            if int(nf["cycle"]) in case.reset_frames:
                skipped += 1
                continue
            w = _world_from_frame(case, fr, hidden[int(fr["cycle"])], params, dtype)
            unknown = _unknown_slots(case, fr, nf)
            excl = _excluded(case, unknown, nf)
            n_excl += len([e for e in excl if e != "ball"])
            cmd = _commands_for(case, int(fr["cycle"]), nf, dtype)
            w1 = step_fn(w, cmd)
            ep, ev, ea, ex = _errors(case, w1, nf, excl, _turn_allowance(case, w, cmd, params))
            steps += 1
            e1 = [max(e1[0], ep), max(e1[1], ev), max(e1[2], ea)]
            ang_excess = max(ang_excess, ex)
            score = max(ep / POS_TOL, ev / VEL_TOL, ex / ANG_TOL)
            if score > worst[0]:
                worst = (score, int(fr["cycle"]))

        def free_run(start):
            w = start
            ef = [0.0, 0.0, 0.0]
            for t in range(len(frames) - 1):
                fr, nf = frames[t], frames[t + 1]
                if int(nf["cycle"]) in case.reset_frames or _unknown_slots(case, fr, nf):
                    # restart from the record: a reset places everything anew; an unknown scripted
                    # command makes the free run diverge from there
                    w = _world_from_frame(case, nf, hidden[int(nf["cycle"])], params, dtype)
                    continue
                w = step_fn(w, _commands_for(case, int(fr["cycle"]), nf, dtype))
                ep, ev, ea, _ = _errors(case, w, nf)
                ef = [max(ef[0], ep), max(ef[1], ev), max(ef[2], ea)]
            return ef

        w0 = _world_from_frame(case, frames[0], hidden[int(frames[0]["cycle"])], params, dtype)
        ef = free_run(w0)
        er = free_run(_refine_start(case, params, dtype, step_fn))
        passed = e1[0] <= POS_TOL and e1[1] <= VEL_TOL and ang_excess <= ANG_TOL
        return TrajectoryReport(
            case=case.name,
            steps=steps,
            skipped_steps=skipped,
            excluded_players=n_excl,
            one_step_pos=e1[0],
            one_step_vel=e1[1],
            one_step_ang=e1[2],
            one_step_ang_beyond_rounding=ang_excess,
            free_pos=ef[0],
            free_vel=ef[1],
            free_ang=ef[2],
            refined_free_pos=er[0],
            has_contact=_has_contact(case),
            passed=passed,
            worst_step=worst[1],
        )
