# configs/skill_go_to_ball_ddpg.yaml with seed 003's own reward (eqs. 3.7-3.10: 100 on success,
# a Gaussian of the distance minus 2, an orientation term; scaled by 0.01 for the learner), kept to
# measure what the reward costs; everything else as there.
env:
  scenario: skill_go_to_ball
  overrides: {reward: seed003_go_to_ball}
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
