# Seed 003's go-to-ball skill with DDPG from demonstrations (issue 20) and seed 003's own reward
# (eqs. 3.7-3.10), with which plain DDPG (skill_go_to_ball_ddpg_seed003.yaml) reaches 0 % success:
# the learner and demonstrations of skill_go_to_ball_ddpgfd.yaml (20,000 transitions of HFO's scripted
# GO_TO_BALL in a store of their own, a quarter of every minibatch; not counted in the budget).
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
  learning_starts: 1000
  demonstrations: {behaviour: go_to_ball, env_steps: 20000, prob: 0.25}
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
