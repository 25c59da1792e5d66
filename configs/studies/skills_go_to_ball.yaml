# Seed 003's go-to-ball skill study (issue 20): python -m jaxsoccer.skills_study --config configs/studies/skills_go_to_ball.yaml
# Trains each run (a python -m jaxsoccer.train config) into runs/skills_go_to_ball/<name>, then plays
# the learned policies and HFO's scripted GO_TO_BALL from the same random starts and from the fixed
# starts below (seed 003's Table 4.4 shape: 25 trials each).
name: skills_go_to_ball
runs:
  - {name: apg, config: configs/skill_go_to_ball_apg.yaml}
  - {name: ddpg, config: configs/skill_go_to_ball_ddpg.yaml}
  - {name: ddpg_seed003_reward, config: configs/skill_go_to_ball_ddpg_seed003.yaml}
  - {name: ddpgfd, config: configs/skill_go_to_ball_ddpgfd.yaml}
  - {name: ddpgfd_seed003_reward, config: configs/skill_go_to_ball_ddpgfd_seed003.yaml}
scripted: {name: scripted GO_TO_BALL, scenario: skill_go_to_ball, overrides: {actions: high_level}, action: Go_To_Ball}
eval: {episodes: 1000, max_steps: 330, seed: 2026, fixed_trials: 25}
fixed_starts:
  - {name: "ahead, 20 m", player: [10.0, 0.0], body: 0.0, ball: [30.0, 0.0]}
  - {name: "behind, 20 m", player: [30.0, 0.0], body: 0.0, ball: [10.0, 0.0]}
  - {name: "to the side, 15 m", player: [20.0, -10.0], body: 0.0, ball: [20.0, 5.0]}
  - {name: "diagonal, 50 m", player: [5.0, -25.0], body: 90.0, ball: [45.0, 25.0]}
