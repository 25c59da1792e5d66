# Seed 003's go-to-ball skill with DDPG (issue 20): one player, the ball anywhere in the offensive
# half (at rest; env.overrides.ball_speed_max: 1.5 rolls it), success when kickable within 330
# cycles. Observation: seed 003's eq. 3.5 (sin / cos of the ball's angle to the body, distance,
# own velocity in the body frame, stamina), each feature mapped from its bounds to [-1, 1] at the
# networks' input (algo.normalise_obs: the raw distance runs to 125 m). Actions: HFO's low-level
# parameterised DASH / TURN / TACKLE / KICK with their continuous parameters (the parameterised
# DDPG form: one score per type and all parameters; TACKLE and KICK are of no use here).
# Reward: approach_ball (the metres gained toward the ball each cycle, + 1 on success), not
# seed 003's eqs. 3.7-3.10: with those (configs/skill_go_to_ball_ddpg_seed003.yaml) the same
# learner succeeds in 1-4 % of trials after 300K steps (the -2 per cycle dominates, and the
# distance term is flat beyond 3 m); see the README's skill study.
env:
  scenario: skill_go_to_ball
  overrides: {reward: approach_ball}
algo:
  name: ddpg
  form: parameterised
  inverting_gradients: true
  normalise_obs: true
  gamma: 0.99
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
  batch_size: 256
  buffer_size: 200000
  learning_starts: 10000
  gradient_steps: 2
  tau: 0.005
  actor: {hidden: [128, 128]}
  critic: {hidden: [128, 128]}
  noise: {kind: gaussian, sigma: 0.2}
train:
  seeds: 1
  num_envs: 64
  total_env_steps: 300000
  chunk_env_steps: 30000
  eval_episodes: 500
  eval_max_steps: 400
  checkpoint_every: 2
