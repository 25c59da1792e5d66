# Seed 002 (DQN, 1v0: one attacker, empty goal) -- the README's default training run.
# Target: greedy goal rate >= 0.95 (seed 002 reports 98.45 %) within 1M env steps.
# Deviations from seed 002, which learned from 84x84 pixels with a CNN:
#  - high-level features (12 for 1v0) and an MLP instead of pixels (see dqn_pixels_1v0.yaml);
#  - rewards scaled by 1e-3 for the learner (goal +1, captured -0.004, out -0.001, step -1e-6):
#    the paper's unclipped +1000 makes Q-targets of order 1000 that Adam approaches slowly;
#    reported returns stay in the paper's units;
#  - Double DQN with a Polyak target (tau 0.01 per update) and 8 updates of batch 256 per vectorised
#    step of 256 envs (8 sampled transitions per env step); replay 200,000; lr 5e-4 (seed 002: 2e-3
#    with its CNN). The loop is bound by the updates (benchmarks/profile_train.py: 85 % of an
#    iteration); 256 envs run it 2x as fast per env step as the former 32 envs x 4 updates of 64
#    (the same 8 samples per env step), with the same greedy result at 1M steps (87.1 % vs 85.8 %).
#    2 updates of 256 per step (2 samples per env step) ran at ~29K env-steps/s but reached only
#    33 % greedy at 1M steps and 83.9 % at 3M. Hard target copies every 500-2000 updates, fewer
#    updates per step, or gamma 0.95 all learned far less within the budget (the goal reward has to
#    propagate back through ~100 cycles).
# No legal-action masks (seed 002 had none): with seed 004's masks a random policy already scores
# ~98 % here (MOVE is never chosen with the ball), without them ~59 % (HFO's random baseline: 41 %).
env:
  scenario: 1v0
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  double: true
  gamma: 0.99
  lr: 5.0e-4
  batch_size: 256
  buffer_size: 200000
  learning_starts: 5000
  train_every: 1
  gradient_steps: 8
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  network: {hidden: [256, 256]}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 300000}
train:
  seeds: 1
  num_envs: 256
  total_env_steps: 1000000
  chunk_env_steps: 65536
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
