"""Write synthetic trajectory cases in the recorded-server format (shared/conformance/README.md).

The shared sample has no tackle, catch, unknown scripted command or trial reset; this generator
produces one with all of them from a scripted command list, simulated with jaxsoccer's own physics
in float64 and rounded as the server's log rounds (1e-4 m, 1e-4 m/cycle, 1e-3 degree), with state
bits and command counters as the server writes them. It tests the conformance *tool* (parsing,
hidden state, exclusions, resets), not the physics.
"""

import math

import jax.numpy as jnp
import numpy as np

from jaxsoccer import physics as ph
from jaxsoccer.conformance.precision import x64

SLOTS = [("l", 11, False), ("r", 1, True), ("r", 2, False)]
NAMES = {ph.DASH: "dash", ph.TURN: "turn", ph.KICK: "kick", ph.TACKLE: "tackle", ph.CATCH: "catch"}


def _cmd_text(kind, power, angle):
    if kind == ph.DASH:
        return f"(dash {power:g} {angle:g})"
    if kind == ph.TURN:
        return f"(turn {angle:g})"
    if kind == ph.KICK:
        return f"(kick {power:g} {angle:g})"
    if kind == ph.TACKLE:
        return f"(tackle {angle:g})"
    if kind == ph.CATCH:
        return f"(catch {angle:g})"
    return None


def script():
    """cycle -> list of (kind, power, angle) per slot; None = no body command."""
    s = {}
    D, T, _K, TK, C = ph.DASH, ph.TURN, ph.KICK, ph.TACKLE, ph.CATCH
    s[1] = [(D, 60, 0), (T, 0, 10), (D, 80, 0)]
    s[2] = [(D, 30, 0), (T, 0, -5), (TK, 0, 20)]  # r2 tackles the ball in front of it
    for c in range(3, 12):
        s[c] = [(D, 50, 45), (T, 0, 3), None]  # r2 frozen: sends nothing
    s[5] = [(D, 50, 45), (T, 0, 3), (D, 100, 0)]  # r2 is frozen; a command sent anyway is ignored
    s[12] = [(D, 100, 0), (D, 40, 0), (D, 100, 0)]
    # trial ends at 12 (referee message), frame 13 is the reset placement
    s[13] = [(T, 0, 30), (C, 0, None), (D, 50, 0)]  # goalie catches right after the reset (None: HFO's aim)
    s[14] = [(D, 40, 0), (C, 0, 10), (D, 50, 0)]  # refused: ban running
    for c in range(15, 19):
        s[c] = [(D, 40, -45), (T, 0, 5), (T, 0, -90)]
    s[16] = [(D, 40, -45), (T, 0, 5), (D, 100, 0)]  # r2's dash: left out of the listing (unknown)
    return s


UNKNOWN = {(16, ("r", 2))}  # commands executed but not listed


def generate():
    """Return (case dict, the exact float64 trajectory) for the scripted game."""
    with x64():
        p = ph.PhysicsParams().deterministic().replace(tackle_rand_factor=0.0)
        P = len(SLOTS)
        w = ph.new_world(P, side=np.array([1, -1, -1]), unum=np.array([11, 1, 2]), goalie=np.array([False, True, False]), params=p, dtype=jnp.float64)
        w = ph.place(w, jnp.array([[44.0, 2.0], [51.0, 0.0], [45.6, 2.2]]), ball_pos=jnp.array([44.7, 2.0]))
        w = w.replace(body=jnp.radians(jnp.array([0.0, 180.0, 180.0])))
        sc = script()
        counts = [dict(kick=0, dash=0, turn=0, catch=0, move=0, tackle=0) for _ in SLOTS]
        tackle_bits = [(None, 0)] * P  # (cycle of tackle, bits)
        frames, commands, npc_commands = [], [], []
        [0] * P

        def frame(w, cycle, cmdbits):
            players = []
            for i, (side, unum, goalie) in enumerate(SLOTS):
                fl = 0x1 | (0x8 if goalie else 0) | cmdbits[i]
                fl |= 0x440 if bool(w.coll_ball[i]) else 0
                fl |= 0x800 if bool(w.coll_player[i]) else 0
                tc, tb = tackle_bits[i]
                if tc is not None and 1 <= cycle - tc <= 10:
                    fl |= tb
                players.append(
                    dict(
                        side=side,
                        unum=unum,
                        goalie=goalie,
                        type=0,
                        x=round(float(w.pos[i, 0]), 4),
                        y=round(float(w.pos[i, 1]), 4),
                        vx=round(float(w.vel[i, 0]), 4),
                        vy=round(float(w.vel[i, 1]), 4),
                        body_deg=round(math.degrees(float(w.body[i])), 3),
                        neck_deg=0.0,
                        stamina=round(float(w.stamina[i]), 4),
                        effort=round(float(w.effort[i]), 6),
                        recovery=round(float(w.recovery[i]), 6),
                        state_hex=hex(fl),
                        counts=dict(counts[i]),
                    )
                )
            return dict(
                cycle=cycle,
                players=players,
                ball=dict(
                    x=round(float(w.ball_pos[0]), 4), y=round(float(w.ball_pos[1]), 4), vx=round(float(w.ball_vel[0]), 4), vy=round(float(w.ball_vel[1]), 4)
                ),
            )

        frames.append(frame(w, 1, [0] * P))
        for cycle in range(1, 19):
            row = list(sc[cycle])
            for i, r in enumerate(row):
                if r and r[0] == ph.CATCH and r[2] is None:  # HFO's client aim: ball direction + 22.62 deg
                    rel = math.degrees(math.atan2(float(w.ball_pos[1] - w.pos[i, 1]), float(w.ball_pos[0] - w.pos[i, 0])) - float(w.body[i]))
                    row[i] = (ph.CATCH, 0, round((rel + 180) % 360 - 180 + 22.6199, 4))
            kind = np.array([r[0] if r else ph.NONE for r in row])
            power = np.array([r[1] if r else 0.0 for r in row], float)
            angle = np.array([r[2] if r else 0.0 for r in row], float)
            c = ph.Commands.make(kind, power, angle, dtype=jnp.float64)
            frozen = np.asarray(w.tackle_cycles) > 0
            can_kick = np.asarray(ph.kickable(w, p))
            fail = np.asarray(ph.tackle_fail_prob(w, p))
            ban = np.asarray(w.catch_ban)
            w1 = ph.step(w, c, p)
            cmdbits = [0] * P
            for i, (side, unum, goalie) in enumerate(SLOTS):
                txt = _cmd_text(kind[i], power[i], angle[i]) if row[i] else None
                entry = dict(cycle=cycle, side=side, unum=unum, hfo_action=None, server_body_cmd=txt)
                if (cycle, (side, unum)) not in UNKNOWN:
                    (commands if side == "l" else npc_commands).append(entry)
                if row[i] is None or frozen[i]:
                    continue
                k = kind[i]
                if k == ph.KICK:
                    cmdbits[i] |= 0x2 | (0 if can_kick[i] else 0x4)
                    counts[i]["kick"] += int(can_kick[i])
                elif k == ph.TACKLE:
                    counts[i]["tackle"] += 1
                    won = bool(w1.tackled[i])
                    tackle_bits[i] = (cycle, 0x1000 if won else (0x2000 if fail[i] >= 1 else 0x3000))
                elif k == ph.CATCH:
                    if goalie and ban[i] == 0:
                        cmdbits[i] |= 0x10 | (0 if bool(w1.caught[i]) else 0x20)
                        counts[i]["catch"] += int(bool(w1.caught[i]))
                else:
                    counts[i][NAMES[k]] += 1
            w = w1
            if cycle == 12:  # the trial ended at 12: frame 13 is the reset placement
                w = ph.place(w, jnp.array([[40.0, -3.0], [51.0, 0.0], [47.0, -2.0]]), ball_pos=jnp.array([50.2, 0.5]), recover=True, params=p)
                w = w.replace(vel=jnp.zeros_like(w.vel))
            frames.append(frame(w, cycle + 1, cmdbits))
        case = dict(
            case="synthetic_tackle_catch_reset",
            description="generated by tests/casegen.py",
            params=dict(server_param=dict(player_rand=0, ball_rand=0, kick_rand=0, wind_rand=0, wind_none=1, tackle_rand_factor=0), player_type=dict(id=0)),
            agents=[dict(side="l", unum=11)],
            referee_msgs_in_range={"12": ["(referee OUT_OF_BOUNDS)"], "13": ["(referee before_kick_off)", "(referee play_on)", "(referee IN_GAME-U-1)"]},
            episode_end_cycle=12,
            episode_end_msgs=["(referee OUT_OF_BOUNDS)"],
            commands=commands,
            npc_commands=npc_commands,
            frames=frames,
        )
        return case
