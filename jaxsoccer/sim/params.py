"""The physics parameters: :class:`PhysicsParams` (rcssserver's server.conf / player types, HFO's
defaults), validated where concrete, a traced pytree under ``jit`` / ``vmap``."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
from flax import struct

from jaxsoccer.sim import field


def _is_concrete_number(v):
    # JAX rebuilds pytrees with other leaves (tracers, batching flags, sentinels): only concrete
    # numbers are validated; booleans never are parameter values.
    if isinstance(v, (jax.core.Tracer, bool, np.bool_)):
        return False
    try:
        np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        return False
    return True


# field -> (low, high, low_inclusive, high_inclusive); None = unbounded.
_RANGES = {
    "ball_size": (0.0, None, False, True),
    "ball_decay": (0.0, 1.0, True, True),
    "ball_rand": (0.0, None, True, True),
    "ball_weight": (0.0, None, False, True),
    "ball_speed_max": (0.0, None, False, True),
    "ball_accel_max": (0.0, None, False, True),
    "player_accel_max": (0.0, None, False, True),
    "player_rand": (0.0, None, True, True),
    "player_weight": (0.0, None, False, True),
    "player_size": (0.0, None, False, True),
    "player_decay": (0.0, 1.0, True, True),
    "player_speed_max": (0.0, None, False, True),
    "inertia_moment": (0.0, None, True, True),
    "dash_power_rate": (0.0, None, True, True),
    "kick_power_rate": (0.0, None, True, True),
    "kickable_margin": (0.0, None, False, True),
    "kick_rand": (0.0, None, True, True),
    "extra_stamina": (0.0, None, True, True),
    "effort_max": (0.0, 1.0, False, True),
    "effort_min": (0.0, 1.0, False, True),
    "stamina_inc_max": (0.0, None, True, True),
    "catchable_area_l_stretch": (1.0, None, True, True),
    "max_dash_power": (None, None, True, True),
    "min_dash_power": (None, None, True, True),
    "max_dash_angle": (-180.0, 180.0, True, True),
    "min_dash_angle": (-180.0, 180.0, True, True),
    "dash_angle_step": (0.0, 360.0, True, True),
    "dash_direction_straight_through": (0.0, 1.0, True, True),
    "side_dash_rate": (0.0, 1.0, True, True),
    "back_dash_rate": (0.0, 1.0, True, True),
    "maxmoment": (-180.0, 180.0, True, True),
    "minmoment": (-180.0, 180.0, True, True),
    "maxpower": (0.0, None, False, True),
    "minpower": (None, 0.0, True, True),
    "tackle_dist": (0.0, None, True, True),
    "tackle_back_dist": (0.0, None, True, True),
    "tackle_width": (0.0, None, False, True),
    "tackle_exponent": (0.0, None, False, True),
    "tackle_cycles": (0.0, None, True, True),
    "tackle_power_rate": (0.0, None, True, True),
    "max_tackle_power": (0.0, None, True, True),
    "max_back_tackle_power": (0.0, None, True, True),
    "tackle_rand_factor": (0.0, None, True, True),
    "foul_exponent": (0.0, None, False, True),
    "foul_cycles": (0.0, None, True, True),
    "catchable_area_l": (0.0, None, False, True),
    "catchable_area_w": (0.0, None, False, True),
    "catch_probability": (0.0, 1.0, True, True),
    "catch_ban_cycle": (0.0, None, True, True),
    "min_catch_angle": (-180.0, 180.0, True, True),
    "max_catch_angle": (-180.0, 180.0, True, True),
    "stamina_max": (0.0, None, False, True),
    "recover_init": (0.0, 1.0, True, True),
    "recover_dec_thr": (0.0, 1.0, True, True),
    "recover_dec": (0.0, None, True, True),
    "recover_min": (0.0, 1.0, True, True),
    "effort_dec_thr": (0.0, 1.0, True, True),
    "effort_dec": (0.0, None, True, True),
    "effort_inc_thr": (0.0, 1.0, True, True),
    "effort_inc": (0.0, None, True, True),
    "wind_force": (0.0, None, True, True),
    "wind_dir": (-360.0, 360.0, True, True),
    "wind_rand": (0.0, None, True, True),
    "wind_weight": (0.0, None, False, True),
    "slowness_on_top_for_left_team": (0.0, None, False, True),
    "slowness_on_top_for_right_team": (0.0, None, False, True),
    "goal_width": (0.0, 2 * field.HALF_WIDTH, False, True),
}

# Parameters that belong to the player type (heterogeneous types): scalar or one value per player.
PLAYER_TYPE_FIELDS = (
    "player_size",
    "player_decay",
    "player_speed_max",
    "inertia_moment",
    "dash_power_rate",
    "kick_power_rate",
    "kickable_margin",
    "kick_rand",
    "extra_stamina",
    "effort_max",
    "effort_min",
    "stamina_inc_max",
    "catchable_area_l_stretch",
)


def _fmt_range(lo, hi, lo_inc, hi_inc):
    left = "-inf" if lo is None else f"{lo:g}"
    right = "inf" if hi is None else f"{hi:g}"
    return ("[" if lo_inc and lo is not None else "(") + left + ", " + right + ("]" if hi_inc and hi is not None else ")")


@struct.dataclass
class PhysicsParams:
    """Every server / player-type parameter the physics uses, with rcssserver's names and the HFO
    server's (v15) defaults (spec section 14). A traced pytree: ``jax.vmap`` over a batch of params
    works (domain randomisation). Player-type fields (``PLAYER_TYPE_FIELDS``) may be scalars or
    per-player arrays of shape ``(P,)``. Angles are degrees, lengths metres.

    Construction with concrete values validates every field and raises ``ValueError`` naming the
    field, its value and the allowed range.
    """

    # ball
    ball_size: float = 0.085
    ball_decay: float = 0.94
    ball_rand: float = 0.05
    ball_weight: float = 0.2
    ball_speed_max: float = 3.0
    ball_accel_max: float = 2.7
    # players (server)
    player_accel_max: float = 1.0
    player_rand: float = 0.1
    player_weight: float = 60.0
    # player type 0
    player_size: float = 0.3
    player_decay: float = 0.4
    player_speed_max: float = 1.05
    inertia_moment: float = 5.0
    dash_power_rate: float = 0.006
    kick_power_rate: float = 0.027
    kickable_margin: float = 0.7
    kick_rand: float = 0.1
    extra_stamina: float = 50.0
    effort_max: float = 1.0
    effort_min: float = 0.6
    stamina_inc_max: float = 45.0
    catchable_area_l_stretch: float = 1.0
    # dash
    max_dash_power: float = 100.0
    min_dash_power: float = -100.0
    max_dash_angle: float = 180.0
    min_dash_angle: float = -180.0
    dash_angle_step: float = 45.0
    # not physics but a gradient surrogate (the simulated values never change): 0 = the true
    # derivative of the quantised dash direction w.r.t. the commanded one (0 where
    # dash_angle_step > 0); 1 = straight through (as if unquantised), for learners that
    # differentiate the simulator (jaxsoccer.algos.apg); in between scales it
    dash_direction_straight_through: float = 0.0
    side_dash_rate: float = 0.4
    back_dash_rate: float = 0.6
    # turn (moment) and kick (power); the kick direction uses the moment range
    maxmoment: float = 180.0
    minmoment: float = -180.0
    maxpower: float = 100.0
    minpower: float = -100.0
    # tackle
    tackle_dist: float = 2.0
    tackle_back_dist: float = 0.0
    tackle_width: float = 1.25
    tackle_exponent: float = 6.0
    tackle_cycles: float = 10.0
    tackle_power_rate: float = 0.027
    max_tackle_power: float = 100.0
    max_back_tackle_power: float = 0.0
    tackle_rand_factor: float = 2.0
    foul_exponent: float = 10.0
    foul_cycles: float = 5.0
    # goalie catch
    catchable_area_l: float = 1.2
    catchable_area_w: float = 1.0
    catch_probability: float = 1.0
    catch_ban_cycle: float = 5.0
    min_catch_angle: float = -180.0  # v19: -90
    max_catch_angle: float = 180.0  # v19: +90
    # stamina
    stamina_max: float = 8000.0
    stamina_capacity: float = 130600.0  # negative disables the capacity limit
    recover_init: float = 1.0
    recover_dec_thr: float = 0.3
    recover_dec: float = 0.002
    recover_min: float = 0.5
    effort_dec_thr: float = 0.3
    effort_dec: float = 0.005
    effort_inc_thr: float = 0.6
    effort_inc: float = 0.01
    # wind (off by default)
    wind_force: float = 0.0
    wind_dir: float = 0.0
    wind_rand: float = 0.0
    wind_weight: float = 10000.0
    # misc
    slowness_on_top_for_left_team: float = 1.0
    slowness_on_top_for_right_team: float = 1.0
    goal_width: float = 14.02

    def __post_init__(self):
        # Runs also when JAX rebuilds the pytree under tracing; validate concrete values only.
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for name, v in values.items():
            if isinstance(v, (str, bytes)):
                raise ValueError(f"PhysicsParams.{name} = {v!r} must be a number, not a string")
        if not all(_is_concrete_number(v) for v in values.values()):
            return
        for name, (lo, hi, lo_inc, hi_inc) in _RANGES.items():
            arr = np.asarray(values[name], dtype=np.float64)
            bad = ~np.isfinite(arr)
            if lo is not None:
                bad |= (arr < lo) if lo_inc else (arr <= lo)
            if hi is not None:
                bad |= (arr > hi) if hi_inc else (arr >= hi)
            if np.any(bad):
                raise ValueError(f"PhysicsParams.{name} = {values[name]!r} is out of range; allowed: {_fmt_range(lo, hi, lo_inc, hi_inc)}")
        pairs = [
            ("min_dash_power", "max_dash_power"),
            ("min_dash_angle", "max_dash_angle"),
            ("minmoment", "maxmoment"),
            ("min_catch_angle", "max_catch_angle"),
            ("effort_min", "effort_max"),
        ]
        for lo_name, hi_name in pairs:
            if np.any(np.asarray(values[lo_name]) > np.asarray(values[hi_name])):
                raise ValueError(f"PhysicsParams.{lo_name} = {values[lo_name]!r} exceeds {hi_name} = {values[hi_name]!r}; allowed: {lo_name} <= {hi_name}")

    @classmethod
    def hfo(cls, **overrides) -> "PhysicsParams":
        """The HFO server (rcssserver 15.2.2 fork) defaults; this is also ``PhysicsParams()``."""
        return cls(**overrides)

    @classmethod
    def v19(cls, **overrides) -> "PhysicsParams":
        """rcssserver 19 defaults: no negative dash power, 1-degree dash steps, back rate 0.7,
        catch direction limited to [-90, 90] degrees."""
        base = dict(min_dash_power=0.0, dash_angle_step=1.0, back_dash_rate=0.7, min_catch_angle=-90.0, max_catch_angle=90.0)
        base.update(overrides)
        return cls(**base)

    def deterministic(self) -> "PhysicsParams":
        """HFO's ``--deterministic``: player_rand = ball_rand = kick_rand = wind_rand = 0."""
        return self.replace(player_rand=0.0, ball_rand=0.0, kick_rand=0.0, wind_rand=0.0)

    @property
    def kickable_area(self):
        """player_size + ball_size + kickable_margin (1.085 m for type 0)."""
        return self.player_size + self.ball_size + self.kickable_margin
