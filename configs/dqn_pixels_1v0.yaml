# Seed 002's pixel set-up (DQN from 84x84 images, 1v0: one attacker, empty goal).
# Target: greedy goal rate >= 0.80 (seed 002 reports 98.45 % with pixels) within this budget.
# Observations: jaxsoccer.pixels, an 84x84 uint8 grayscale frame of the attacking half rendered in JAX
# inside the step (an approximation of the paper's downsampled monitor screenshots); the learner
# stacks the last 4 frames (seed 002), and the replay stores single uint8 frames and rebuilds the
# stacks by index (about 14 KB per transition: obs + next_obs frames).
# Network: the small_cnn torso, the Nature DQN layout (conv 8x8/4, 4x4/2, 3x3/1, dense 512; inputs
# scaled to [0, 1]) at half the conv widths (see the deviations below; nature_cnn is seed 002's).
# Deviations from seed 002:
#  - rewards scaled by 1e-3 for the learner (as in dqn_1v0.yaml); reported returns stay in env units;
#  - replay 50,000 transitions (seed 002: 120,000) to keep the replay (~0.7 GB) and the final
#    checkpoint small; 32 vectorised envs, one update of batch 32 per vectorised step (1 update
#    per 32 env steps), lr 2.5e-4 with Adam (seed 002: 2e-3);
#  - the small_cnn torso (the Nature layout at half the conv widths): on a 2-core CPU one
#    vectorised step costs about 0.1 s with it and one update, against 0.8 s with nature_cnn and
#    two updates, so this budget trains in about 15 minutes instead of 2 hours. On a GPU, set
#    network.torso: nature_cnn for seed 002's network;
#  - Double DQN with a Polyak target (tau 0.01), which dqn_1v0.yaml found to propagate the goal
#    reward far better than hard copies (seed 002: DQN, hard target);
#  - no legal-action mask (action_mask: false), as in seed 002: with seed 004's mask (kickable ->
#    SHOOT / DRIBBLE, else MOVE) a uniformly random legal policy already scores ~98 % on 1v0, so the
#    target would say nothing. Without it a uniformly random policy scores ~64 % (the rest run out
#    of time: SHOOT / DRIBBLE away from the ball do nothing), so >= 80 % has to be learned.
env:
  scenario: 1v0
  overrides: {obs: pixels, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  double: true
  gamma: 0.99
  lr: 2.5e-4
  batch_size: 32
  buffer_size: 50000
  learning_starts: 5000
  train_every: 1
  gradient_steps: 1
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  frame_stack: 4
  network: {torso: small_cnn, hidden: [512]}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 100000}
train:
  seeds: 1
  num_envs: 32
  total_env_steps: 300000
  chunk_env_steps: 20000
  eval_episodes: 1000
  eval_max_steps: 1000
  checkpoint_every: 100
