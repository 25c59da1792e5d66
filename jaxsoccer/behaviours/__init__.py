"""The agent2d behaviours: HFO's actions and the scripted players' skills, each ONE physics body
command per cycle. Imports the physics and ``jaxsoccer.sim`` only; the HFO layer calls it.

Written from ``shared/spec/hfo.md`` sections 4.0-4.5 and 7 (no agent2d / librcsc code). The same
functions serve the controlled agents (``jaxsoccer.game.actions``) and the scripted players (``jaxsoccer.game.scripted``).

Calling convention (every behaviour)::

    cmd = behaviour(ctx, i, *args)          # -> BodyCmd(kind, power, angle, ok), scalars

``ctx`` is a :class:`SkillContext` (the world, the parameters, the static layout as arrays and the
per-cycle precomputations such as the intercept table), ``i`` the player's slot (a Python int or a
traced int32, so callers can ``jax.vmap`` over players). Targets passed in (MOVE_TO, KICK_TO,
DRIBBLE_TO) are **world-frame metres**; teammate / opponent arguments (PASS, MARK_PLAYER) are
**slots**. Internally every behaviour works in the player's **own frame** (spec section 0: the
defense rotated by 180 degrees, so the goal it defends is at x' = -52.5 and the one a player
attacks is at x' = +52.5). Commands are relative to the body (dash / kick / tackle / catch
directions) or a turn moment, so they need no conversion back. ``BodyCmd.angle`` is in **degrees**
(as :class:`physics.Commands` takes it), ``BodyCmd.ok`` is HFO's success value of spec 4.5 (the
"last action success" feature). Units: metres, cycles, m/cycle, radians inside.

Performance notes (everything runs for every player under ``vmap``; see ``jaxsoccer.game.scripted``):

* the intercept table (:func:`SkillContext.create`: reach cycles of every player to the predicted
  ball path, ``K_REACH`` steps) is computed once per game and shared by MOVE, INTERCEPT, the goalie
  and the formations;
* the planners (:func:`shot_plan`, :func:`pass_candidates`, :func:`dribble_search`,
  :func:`self_pass_search`) are dense array programs with fixed sizes (25 targets x 6 speeds x
  ``N_PATH`` steps x players for a shot) and are meant to run for ONE player per game; pass
  ``side=+1`` / ``side=-1`` (static) when the team of ``i`` is known statically to restrict the
  opponent / teammate sets to that team's slots.

Simplifications against agent2d (documented choices; constants were set from the spec and then
frozen, never tuned towards any measured result):

* go_to aims the player's inertia *stopping point* (position + v / (1 - decay)) at the target and
  dashes with the power that puts it there (at most ``power``); it turns when the body is off by
  more than max(12 deg, asin(dir_thr / dist)); a back dash replaces the turn only where asked
  (``back_ok``, the goalie); no side / 45-degree dashes.
* reach estimates (intercept table, path checks): the linear motion model of the physics spec
  (drift of the current velocity plus n full-power dashes from rest along the straight line) with
  0-3 turns counted from the inertia limits 180 / (1 + inertia |v|) of successive turns; no
  stamina, no noise, no reaction delay for opponents. intercept() heads with the tolerance the
  table assumed (asin(control radius / distance)), so plan and execution agree.
* smart_kick: the spec's kick table (35 intermediate states on three rings, sequences of up to
  three kicks, the spec's scores); the opponents' threat to an intermediate position is the
  distance test of :func:`jaxsoccer.behaviours.kicking._opponent_penalty` (no reaction model),
  and no "might miss" term (kick noise). A sequence is re-planned every cycle, as HFO's SHOOT is.
* the agent's DRIBBLE (``agent_dribble``) follows HFO's doDribble: no shot; turn to the forward
  direction; the best short dribble if it beats holding, else ``Body_HoldBall`` (``holding``:
  turn, keep in front, best keep point, stop; the keep-point score uses the opponents' control
  and tackle distances and the keep-distance rate, not their body lines); the queued dribble
  turns / dashes continue on the next DRIBBLE or REORIENT without the ball.
* the action-chain search of agent2d has depth 1 here (passes, short dribbles and self passes are
  scored with the field evaluation E of their end state; no crosses, no second actions).
* shot safety (spec 4.3): the goalie / field opponents may not reach the ball (radius 1.2 m catch
  inside the penalty area else 1.085 m kick, +0.15 m) before it crosses the line; "never
  reaches" = the same test with one extra cycle for the opponent.
* hand-coded agents follow the spec's summary (section 7.4), see ``jaxsoccer.game.scripted``.

Modules, bottom to top: ``context`` (BodyCmd, SkillContext and the intercept table, the reach
model), ``movement``, ``kicking``, ``evaluation``, ``formation``, ``shooting``, ``passing``,
``dribbling``, ``holding``, ``agent_dribble``, ``high_level`` (HFO's actions), ``defence``,
``goalkeeper``. This package exports
every public name of them, so ``from jaxsoccer import behaviours as sk; sk.shoot(ctx, i)`` works.
"""

from __future__ import annotations

from jaxsoccer.behaviours.agent_dribble import (  # noqa: F401
    INTENT_WIDTH,
    continue_dribble,
    dribble_agent,
    dribble_without_ball,
    reorient_agent,
)
from jaxsoccer.behaviours.context import (  # noqa: F401
    BIG,
    CATCH_AIM_DEG,
    COS12,
    GOAL_HW,
    GOAL_X,
    HFO_KICK_BUFFER,
    K_REACH,
    MEMORY_WIDTH,
    N_PATH,
    NPC_SHOOT_DIST,
    PASS_END_DIRECT,
    PASS_END_LEAD,
    PASS_END_THROUGH,
    PEN_HW,
    PEN_X,
    SHOOTABLE_DIST,
    SHOT_BUFFER,
    SHOT_SPEEDS,
    SHOT_TARGETS,
    TACKLE_PROB_MOVE,
    BodyCmd,
    Frame,
    Kin,
    SkillContext,
    ball_path,
    catch_reach,
    cmd_catch,
    cmd_dash,
    cmd_kick,
    cmd_none,
    cmd_tackle,
    cmd_turn,
    commands_of,
    control_radius,
    dash_dist,
    first_of,
    kin_of,
    make_context,
    own_state,
    reach_ok,
    select,
    team_sets,
    to_commands,
    with_ok,
)
from jaxsoccer.behaviours.defence import (  # noqa: F401
    block,
    defend_goal,
    defend_goal_thesis,
    go_to_ball_thesis,
    mark_player,
    reduce_angle_to_goal,
)
from jaxsoccer.behaviours.dribbling import (  # noqa: F401
    DRIBBLE_DASHES,
    DRIBBLE_DIRS,
    DRIBBLE_FRONT,
    T_DRIBBLE,
    TRAP_MAX_X,
    DribbleSet,
    SelfPassSet,
    dribble_search,
    dribble_to,
    hard_kick_at_goal,
    keep_in_front,
    opponent_kickable,
    self_pass_search,
)
from jaxsoccer.behaviours.evaluation import (  # noqa: F401
    field_eval,
    in_play_area,
    ray_reach,
)
from jaxsoccer.behaviours.formation import (  # noqa: F401
    DEFENSE_FORMATION,
    OFFENSE_FORMATION,
    formation_home,
    home_and_power,
    normal_dash_power,
    offside_line,
    our_defense_line,
    recovery_mode,
    their_defense_line,
)
from jaxsoccer.behaviours.goalkeeper import (  # noqa: F401
    GOALIE_APEX_X,
    GOALIE_LINE_X,
    GOALIE_Y_MAX,
    goalie,
    goalie_move,
    goalie_position,
)
from jaxsoccer.behaviours.high_level import (  # noqa: F401
    ball_to_own_goal,
    basic_tackle,
    catch,
    dribble_to_behaviour,
    go_to_ball,
    intercept_behaviour,
    kick_to,
    move,
    move_to,
    noop,
    plan_tackles,
    reorient,
    tackle_choice,
    tackle_or_foul_prob,
    tackle_v12,
)
from jaxsoccer.behaviours.holding import (  # noqa: F401
    hold_ball,
    keep_point_score,
)
from jaxsoccer.behaviours.kicking import (  # noqa: F401
    kick_accel_cmd,
    kick_rate,
    max_speed_along,
    smart_kick,
    smart_kick_info,
)
from jaxsoccer.behaviours.movement import (  # noqa: F401
    dash_signed,
    go_to,
    intercept,
    team_reach,
    turn_cmd,
    turn_to_point,
)
from jaxsoccer.behaviours.passing import (  # noqa: F401
    PASS_END,
    PASS_OFFSETS,
    PassSet,
    best_pass,
    forced_pass_point,
    pass_candidates,
    pass_to,
    pass_to_info,
    valid_receiver,
)
from jaxsoccer.behaviours.receiving import (  # noqa: F401
    HEARD,
    RECEIVE_COLUMNS,
    RECEIVE_STEPS,
    pass_message,
    receive_pass,
)
from jaxsoccer.behaviours.shooting import (  # noqa: F401
    ShotPlan,
    kick_intent,
    shoot,
    shoot_info,
    shoot_with_plan,
    shoot_with_plan_info,
    shot_plan,
)
