# Seed 003's go-to-ball skill with DDPG (issue 20): one player, the ball anywhere in the offensive
# half (at rest; env.overrides.ball_speed_max: 1.5 rolls it), success when kickable within 330
# cycles. Observation: seed 003's eq. 3.5 (sin / cos of the ball's angle to the body, distance,
# own velocity in the body frame, stamina); reward eqs. 3.7-3.10 (100 on success, a Gaussian of the
# distance minus 2, an orientation term), scaled by 0.01 for the learner. Actions: HFO's low-level
# parameterised DASH / TURN / TACKLE / KICK with their continuous parameters (the parameterised
# DDPG form: one score per type and all parameters; TACKLE and KICK are of no use here).
env:
  scenario: skill_go_to_ball
algo:
  name: ddpg
  form: parameterised
  inverting_gradients: true
  gamma: 0.99
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
  batch_size: 256
  buffer_size: 200000
  learning_starts: 10000
  gradient_steps: 2
  tau: 0.005
  reward_scale: 0.01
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
