"""HFO's observation features (spec hfo.md sections 2, 3 and 3.1), computed from the true state.

Two feature sets, both in the observing agent's **own frame** (the offense sees the server frame;
the defense sees it rotated by 180 degrees: x' = -x, y' = -y, angles + pi):

* :func:`high_level` -- 12 + 6T + 3O values (T teammates, O opponents): normalised positions,
  kickable flag, goal distance / direction / opening, nearest-opponent distances, pass openings,
  teammate and opponent (x, y, raw unum) triples, the last-action flag and stamina. Missing entries
  are HFO's -2 sentinel; unums are raw numbers (up to 11).
* :func:`low_level` -- 59 + 9T + 9O values in [-1, 1]: validity flags, (sin, cos) angle pairs,
  proximities (1 - 2 min(d / d_max, 1)), eleven fixed landmarks, out-of-bounds proximities, ball,
  8 values per teammate / opponent, unums / 100 and the last-action flag.

Source of the values (HFO's ``--fullstate`` perception): positions, body angles, stamina and the
stored **post-decay** velocities of the :class:`~jaxsoccer.physics.World`. History-dependent
entries come from the state: frozen = tackle or foul-charge countdown > 0, the collision flags are
the world's last-step flags (``coll_ball`` / ``coll_player`` / ``coll_post``), the last-action flag
is passed in (``EnvState.last_action_ok``). HFO's world-model details that are reproduced:

* kickable means ball centre within **1.03 m** of the agent centre (the server's 1.085 m minus the
  world model's 0.055 m buffer), not 1.085 m;
* the opponent-control rule of the low-level ball velocity (features 55-57): the ball is reported
  at rest when the agent is not kickable and the opponent nearest to the ball (skipping opponents in
  a tackle countdown) is within 1.085 + min(0.25, 0.02 d_ab) + min(0.25, 0.02 d_ao) of it;
* teammates and opponents are sorted by distance from the agent, and the same order is used in
  every block; the low-level set lists only players with own-frame x > 0 (HFO's quirk).

Not reproduced (documented deviations): HFO's rare "forced kickable" world-model case between
1.03 and 1.084 m (it depends on librcsc's interception estimate), and the lag of the opponents'
state at the first observation of a trial (spec 3.1; not reproducible from the true state).

**Defense and the low-level set** (spec 3.1): HFO lists a teammate / opponent only when its
own-frame x > 0, which for a defense agent (whose area is x' < 0) excludes everybody inside the
HFO area: its player blocks are zeros and its unums -1. ``faithful_defense=True`` reproduces that
(the recorded defense data need it); the default (``False``) lists every enabled player for a
defense agent, since the faithful set carries no information about the other players and a
learner could hardly defend with it (flag the deviation when comparing with HFO defense results).
Offense agents always follow HFO's x > 0 rule, which lists every player inside the HFO area.

Everything is pure and jittable: ``agent_slot`` may be a traced int32 (``jax.vmap`` over agents;
it must then be one of ``layout.agent_slots``); only the team sizes T and O must be static, which
they are whenever the agent's team is known (a concrete slot, all controlled agents on one team,
equal team sizes, or ``team=``). The teams are static slices of the player arrays; teammates and
opponents are ordered with one sort per block (a dense counting sort, :func:`geometry.rank_select`)
and picked with one-hot masks (dense, no gathers); directions use :func:`geometry.atan2` and angle
differences the addition formulas (XLA's CPU ``atan2`` / ``sin`` are slow). The output dtype is
the world's float dtype (float32 by default, float64 under x64); :func:`observe` always returns
float32.

Angles are radians, lengths metres, speeds m/cycle.
"""

from __future__ import annotations

from typing import Tuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxsoccer.behaviours.context import hfo_kickable_distance
from jaxsoccer.game.feature_sets import ball_controlled_by_opponent, high_level, low_level
from jaxsoccer.game.framing import (
    BALL_VEL_DIR,
    BLOCK_VEL_DIR,
    FEAT_INVALID,
    LANDMARKS,
    LOW_LEVEL_BASE,
    PLAYER_BLOCK,
    SELF_VEL_DIR,
    high_level_size,
    low_level_size,
    norm,
    player_order,
    proximity,
    team_sizes,
)
from jaxsoccer.physics import PhysicsParams, kickable_area

# --------------------------------------------------------------------- env-level interface


def _check_obs(cfg):
    if cfg.obs == "pixels":
        raise ValueError(
            "EnvConfig.obs = 'pixels' is not provided by jaxsoccer.game.features (pixels come from the renderer module); features supports 'high_level' and 'low_level'"
        )
    if cfg.obs not in ("high_level", "low_level"):
        raise ValueError(f"EnvConfig.obs = {cfg.obs!r}; features supports 'high_level' and 'low_level'")


def _agent_groups(layout):
    """[(side, [agent indices], [slots])] for the offense and the defense agents."""
    groups = []
    for side in (1, -1):
        idx = [a for a, s in enumerate(layout.agent_slots) if layout.side[s] == side]
        if idx:
            if idx != list(range(idx[0], idx[-1] + 1)):
                raise ValueError(f"layout.agent_slots = {layout.agent_slots} must list the offense agents first, then the defense agents")
            groups.append((side, idx, [layout.agent_slots[a] for a in idx]))
    return groups


OBS_SUBSETS = ("none", "seed001_defense", "seed004_14")


def subset_indices(name: str, T: int, O: int) -> Tuple[int, ...]:
    """Indices of a published subset of the high-level features (spec hfo.md section 2, variants):

    * ``seed001_defense``: 10 + 3T + 2O + 1 entries -- 0..9, the T teammate-to-opponent distances,
      the teammates' (x, y), the opponents' (x, y) and the last-action flag (seed 001's defender);
    * ``seed004_14``: {0, 1, 2, 3, 4, 5, 9}, teammate goal opening, teammate-to-opponent distance,
      pass opening, teammate (x, y), last action, stamina (14 entries for T = 1).
    """
    mates_xy = [10 + 3 * T + 3 * k + j for k in range(T) for j in (0, 1)]
    last, stamina = 10 + 6 * T + 3 * O, 11 + 6 * T + 3 * O
    if name == "seed001_defense":
        opp_xy = [10 + 6 * T + 3 * k + j for k in range(O) for j in (0, 1)]
        return tuple(range(10)) + tuple(range(10 + T, 10 + 2 * T)) + tuple(mates_xy) + tuple(opp_xy) + (last,)
    if name == "seed004_14":
        return (0, 1, 2, 3, 4, 5, 9) + tuple(range(10, 10 + 3 * T)) + tuple(mates_xy) + (last, stamina)
    raise ValueError(f"unknown obs_subset {name!r}; choose one of {', '.join(OBS_SUBSETS)}")


def _subset_of(cfg, layout, slot):
    name = getattr(cfg, "obs_subset", "none")
    if name == "none":
        return None
    if cfg.obs != "high_level":
        raise ValueError(f"obs_subset = {name!r} selects high-level features; it needs obs = 'high_level', not {cfg.obs!r}")
    return subset_indices(name, *team_sizes(layout, layout.side[slot]))


def feature_sizes(cfg, layout) -> Tuple[int, ...]:
    """The HFO feature count of every controlled agent (``layout.agent_slots`` order)."""
    _check_obs(cfg)
    fn = high_level_size if cfg.obs == "high_level" else low_level_size
    sizes = []
    for s in layout.agent_slots:
        sub = _subset_of(cfg, layout, s)
        sizes.append(len(sub) if sub is not None else fn(*team_sizes(layout, layout.side[s])))
    return tuple(sizes)


def feature_size(cfg, layout) -> int:
    """Width of :func:`observe`'s rows: the largest per-agent feature count (agents of the smaller
    team, when offense and defense agents have different counts, are zero-padded at the end)."""
    sizes = feature_sizes(cfg, layout)
    return max(sizes) if sizes else 0


def observe(state, cfg, layout, physics=None):
    """Features of every controlled agent: ``(A, feature_size)`` float32, rows in
    ``layout.agent_slots`` order, last-action entries from ``state.last_action_ok`` (A,).

    ``cfg.obs`` selects 'high_level' or 'low_level' ('pixels' raises ``ValueError``); for the
    low-level set ``cfg.faithful_defense_low_level`` selects HFO's empty player blocks for defense
    agents. Each row is exactly the agent's HFO vector; when offense and defense agents have
    different counts the shorter rows are zero-padded at the end (see :func:`feature_sizes`).
    ``physics``: the PhysicsParams behind the kickable tests (default: HFO's defaults).
    """
    _check_obs(cfg)
    width = feature_size(cfg, layout)
    A = layout.num_agents
    world = state.world
    if A == 0:
        return jnp.zeros((0, width), jnp.float32)
    ok = jnp.asarray(state.last_action_ok, bool)
    pp = PhysicsParams() if physics is None else physics
    area = kickable_area(pp, world.num_players, world.pos.dtype)  # the server's, for the opponent-control rule
    kick_dist = hfo_kickable_distance(pp, world.num_players, world.pos.dtype)  # HFO's own test
    out = []
    # layout.agent_slots lists the offense agents first, then the defense agents: the groups are
    # contiguous, so their rows concatenate in agent order
    for side, idx, slots in _agent_groups(layout):
        if cfg.obs == "high_level":
            fn = lambda s, o, side=side: high_level(world, layout, s, o, team=side, kickable_dist=kick_dist[s])
        else:
            fn = lambda s, o, side=side: low_level(
                world, layout, s, o, team=side, faithful_defense=cfg.faithful_defense_low_level, kickable_dist=kick_dist[s], control_area=area[s]
            )
        f = jax.vmap(fn)(jnp.asarray(slots, jnp.int32), ok[idx[0] : idx[-1] + 1]).astype(jnp.float32)
        sub = _subset_of(cfg, layout, slots[0])
        if sub is not None:
            f = f[:, jnp.asarray(sub)]
        if f.shape[-1] < width:
            f = jnp.pad(f, ((0, 0), (0, width - f.shape[-1])))
        out.append(f)
    return out[0] if len(out) == 1 else jnp.concatenate(out, axis=0)


def _high_level_bounds(T, O):
    n = high_level_size(T, O)
    lo = np.full(n, -1.0, np.float32)
    hi = np.full(n, 1.0, np.float32)
    if O == 0:
        lo[9] = hi[9] = FEAT_INVALID
    b = 10
    lo[b : b + 3 * T] = FEAT_INVALID  # missing teammates (and all -2 distances when O = 0)
    if O == 0:
        hi[b + T : b + 2 * T] = FEAT_INVALID
    b += 3 * T
    for k in range(T + O):  # (x, y, unum) triples
        lo[b + 3 * k : b + 3 * k + 3] = FEAT_INVALID
        hi[b + 3 * k + 2] = 11.0
    return lo, hi


def feature_bounds(cfg, layout):
    """``(low, high)`` float32 arrays of shape ``(A, feature_size)`` covering every value each entry
    can take: [-1, 1] in general; for the high-level set -2 sentinels where a player may be missing
    (always -2 for the nearest-opponent entry when O = 0) and raw unums up to 11; zero padding is
    [0, 0]. Meant for gymnasium ``Box`` spaces."""
    width = feature_size(cfg, layout)
    A = layout.num_agents
    low = np.zeros((A, width), np.float32)
    high = np.zeros((A, width), np.float32)
    for a, s in enumerate(layout.agent_slots):
        T, O = team_sizes(layout, layout.side[s])
        if cfg.obs == "high_level":
            lo, hi = _high_level_bounds(T, O)
        else:
            n = low_level_size(T, O)
            lo, hi = np.full(n, -1.0, np.float32), np.full(n, 1.0, np.float32)
        sub = _subset_of(cfg, layout, s)
        if sub is not None:
            lo, hi = lo[list(sub)], hi[list(sub)]
        low[a, : lo.size] = lo
        high[a, : hi.size] = hi
    return low, high


__all__ = [
    "FEAT_INVALID",
    "LANDMARKS",
    "LOW_LEVEL_BASE",
    "PLAYER_BLOCK",
    "BLOCK_VEL_DIR",
    "SELF_VEL_DIR",
    "BALL_VEL_DIR",
    "high_level",
    "low_level",
    "observe",
    "feature_size",
    "feature_sizes",
    "feature_bounds",
    "high_level_size",
    "low_level_size",
    "team_sizes",
    "player_order",
    "ball_controlled_by_opponent",
    "norm",
    "proximity",
]
