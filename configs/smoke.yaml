# Smoke run: DQN on 1v0 (empty goal) for a few thousand env steps -- checks the whole pipeline
# (env, learner, checkpoints, evaluation, outputs) end to end in well under a minute on a laptop.
env:
  scenario: 1v0
  overrides: {action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  gamma: 0.99
  lr: 1.0e-3
  batch_size: 32
  buffer_size: 20000
  learning_starts: 500
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  network: {hidden: [64, 64]}
  epsilon: {schedule: linear, start: 1.0, end: 0.05, steps: 4000}
train:
  seeds: 1
  num_envs: 16
  total_env_steps: 8000
  chunk_env_steps: 4000
  eval_episodes: 100
  eval_max_steps: 600
  checkpoint_every: 1
