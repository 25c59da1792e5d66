# Seed 003's shoot-to-goal study on the empty goal (issue 20): python -m jaxsoccer.skills_study --config configs/studies/skills_shoot.yaml
# Trains each run into runs/skills_shoot/<name>, then plays the learned policies and HFO's scripted
# SHOOT from the same random starts and from the fixed starts below (25 trials each).
name: skills_shoot
runs:
  - {name: apg, config: configs/skill_shoot_apg.yaml}
  - {name: ddpg, config: configs/skill_shoot_ddpg.yaml}
  - {name: ddpgfd, config: configs/skill_shoot_ddpgfd.yaml}
scripted: {name: scripted SHOOT, scenario: skill_shoot_to_goal, overrides: {actions: high_level}, action: Shoot}
eval: {episodes: 1000, max_steps: 100, seed: 2026, fixed_trials: 25}
fixed_starts:
  - {name: "centre, 16 m, facing the goal", player: [35.9, 0.0], body: 0.0, ball: [36.5, 0.0]}
  - {name: "centre, 25 m, facing away", player: [28.1, 0.0], body: 180.0, ball: [27.5, 0.0]}
  - {name: "wide, 20 m", player: [40.0, -15.6], body: 90.0, ball: [40.0, -15.0]}
  - {name: "near the line, 12 m", player: [49.5, 11.1], body: -90.0, ball: [49.5, 11.7]}
