"""Named scenarios ("N offense v M defense", HFO's naming; M >= 1 always includes the goalie).

``SCENARIOS`` maps each name to its ``EnvConfig`` and default parameter overrides;
:mod:`jaxsoccer.registry` registers them. ``jaxsoccer.make(name, **overrides)`` accepts overrides of any ``EnvConfig`` field (team sizes,
obs / action modes, NPC styles, reward ...) and of any ``EnvParams`` / ``PhysicsParams`` field
(frames_per_trial, offense_on_ball, ball spawn range, physics constants ...).

| name | offense | defense | notes |
|---|---|---|---|
| 1v0 | 1 agent | - | empty goal |
| 1v1 | 1 agent | goalie NPC | |
| 1v2, 2v1, 2v2, 3v3, 4v5 | 1 agent + NPCs | NPCs (goalie first) | |
| defense_1v2 | 1 NPC | 1 agent + goalie NPC | seed 001's set-up |
| defense_2v2 | 2 NPCs | 1 agent + goalie NPC | HFO's defense example |
| empty_goal | 1 agent | - | gym-soccer SoccerEmptyGoal (500 frames, shaped reward, low level) |
| against_keeper | 1 agent | goalie NPC | gym-soccer SoccerAgainstKeeper (on ball, ball x = 0.6) |
| skill_go_to_ball | 1 agent | - | seed 003's go-to-ball skill (``game.skill_tasks``): low-level actions, eq. 3.5 observation, 330 cycles |
| skill_shoot_to_goal | 1 agent | - | seed 003's shooting skill: the ball kickable within 30 m of the goal, low-level actions, eq. 3.11 observation, 100 cycles |
| skill_shoot_vs_keeper | 1 agent | scripted goalie | the shooting skill against HFO's scripted goalie |
"""

from __future__ import annotations

from jaxsoccer.game.params import EnvConfig


def _offense(n_off, n_def, name):
    return EnvConfig(name=name, offense_agents=1, offense_npcs=n_off - 1, defense_npcs=n_def)


def _skill(name, obs, reward, task, spawn, keepers=0):
    """A seed 003 skill task (``game.skill_tasks``): one agent on low-level actions, no masks."""
    return EnvConfig(name=name, obs=obs, actions="low_level", reward=reward, task=task, spawn=spawn, defense_npcs=keepers, action_mask=False)


def _shoot(name, keepers):
    return _skill(name, "skill_shoot", "ball_to_goal", "shoot_to_goal", "skill_shoot_to_goal", keepers)


SCENARIOS = {
    "1v0": (_offense(1, 0, "1v0"), {}),
    "1v1": (_offense(1, 1, "1v1"), {}),
    "1v2": (_offense(1, 2, "1v2"), {}),
    "2v1": (_offense(2, 1, "2v1"), {}),
    "2v2": (_offense(2, 2, "2v2"), {}),
    "3v3": (_offense(3, 3, "3v3"), {}),
    "4v5": (_offense(4, 5, "4v5"), {}),
    "defense_1v2": (
        EnvConfig(name="defense_1v2", offense_agents=0, offense_npcs=1, defense_agents=1, defense_npcs=1, action_set="hfo_defense", reward="hfo"),
        {},
    ),
    "defense_2v2": (
        EnvConfig(name="defense_2v2", offense_agents=0, offense_npcs=2, defense_agents=1, defense_npcs=1, action_set="hfo_defense", reward="hfo"),
        {},
    ),
    "empty_goal": (EnvConfig(name="empty_goal", obs="low_level", actions="low_level", reward="gym_soccer"), {"frames_per_trial": 500}),
    "against_keeper": (
        EnvConfig(name="against_keeper", defense_npcs=1, obs="low_level", actions="low_level", reward="gym_soccer"),
        {"frames_per_trial": 500, "offense_on_ball": 1, "ball_x_min": 0.6, "ball_x_max": 0.6},
    ),
    "skill_go_to_ball": (
        _skill("skill_go_to_ball", "skill_go_to_ball", "seed003_go_to_ball", "go_to_ball", "skill_go_to_ball"),
        # the whole offensive half (HFO's area), 330 cycles, no untouched-ball rule
        {"frames_per_trial": 330, "untouched_time": -1, "ball_x_min": 0.0, "ball_x_max": 1.0, "ball_y_min": -1.0, "ball_y_max": 1.0},
    ),
    "skill_shoot_to_goal": (_shoot("skill_shoot_to_goal", 0), {"frames_per_trial": 100, "untouched_time": -1}),
    "skill_shoot_vs_keeper": (_shoot("skill_shoot_vs_keeper", 1), {"frames_per_trial": 100, "untouched_time": -1}),
}
