# Seed 002 (DQN, 1v0: one attacker, empty goal) -- the README's default training run.
# Target: greedy goal rate >= 0.95 (seed 002 reports 98.45 %) within 1M env steps.
# Deviations from seed 002, which learned from 84x84 pixels with a CNN:
#  - high-level features (12 for 1v0) and an MLP instead of pixels (see dqn_pixels_1v0.yaml);
#  - rewards scaled by 1e-3 for the learner (goal +1, captured -0.004, out -0.001, step -1e-6):
#    the paper's unclipped +1000 makes Q-targets of order 1000 that Adam approaches slowly;
#    reported returns stay in the paper's units;
#  - 32 vectorised envs, replay 120,000 (seed 002), lr 1e-3 (seed 002: 2e-3 with its CNN).
# No legal-action masks (seed 002 had none): with seed 004's masks a random policy already scores
# ~98 % here (MOVE is never chosen with the ball), without them ~59 % (HFO's random baseline: 41 %).
env:
  scenario: 1v0
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  gamma: 0.99
  lr: 1.0e-3
  batch_size: 64
  buffer_size: 120000
  learning_starts: 5000
  train_every: 1
  gradient_steps: 1
  reward_scale: 0.001
  target_update: hard
  target_update_every: 500
  network: {hidden: [128, 64]}
  epsilon: {schedule: linear, start: 1.0, end: 0.02, steps: 60000}
train:
  seeds: 1
  num_envs: 32
  total_env_steps: 200000
  chunk_env_steps: 20000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
