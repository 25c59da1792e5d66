# Seed 002's pixel set-up (DQN from 84x84 images, 1v0: one attacker, empty goal).
# Target: greedy goal rate >= 0.80 (seed 002 reports 98.45 % with pixels) within this budget.
# Observations: jaxsoccer.render.pixels, an 84x84 uint8 grayscale frame of the attacking half rendered in JAX
# inside the step (an approximation of the paper's downsampled monitor screenshots); the learner
# stacks the last 4 frames (seed 002), and the replay stores single uint8 frames and rebuilds the
# stacks by index (about 14 KB per transition: obs + next_obs frames).
# Network: the small_cnn torso, the Nature DQN layout (conv 8x8/4, 4x4/2, 3x3/1, dense 512; inputs
# scaled to [0, 1]) at half the conv widths, with a dueling head (see the deviations below;
# nature_cnn is seed 002's).
# Budget: total_env_steps counts env steps of 4 cycles each (action_repeat: 4), so its 320,000 steps
# are at most 1,280,000 server cycles (fewer: a step ends early at a trial end).
# Result (benchmarks/results/learning.json): 84.3 % epsilon-greedy goals at epsilon 0.05, the
# evaluation protocol of Atari DQN (Mnih et al. 2015; 2 seeds x 500 episodes: 84.6 %, 84.0 %), and
# 67.9 % greedy goals (64.2 %, 71.6 %), after 320,000 steps per seed; about 60 min on 2 CPU cores
# (one seed per core). The >= 80 % target is met under the epsilon-0.05 protocol only; greedy
# misses it. (240,000 steps: 81.8 % / 61.7 % greedy; 160,000: 78.2 % / 56.7 %.)
# The greedy policy deadlocks on no-op actions (README, "Pixel observations"): it reaches the ball
# with MOVE and keeps choosing MOVE, which has nothing left to do, or it starts with SHOOT /
# DRIBBLE, which do nothing without the ball. The image then stops changing, and no-op actions are
# worth only gamma^n times the state's value, a gap below the policy's Q errors there; a greedy
# policy never leaves such a state, an epsilon-greedy one does.
# policy_average saves a moving average of the online parameters (rate 0.001 per update): the last
# online snapshot's greedy rate is far lower (40.9 % / 50.3 % per seed at 160,000 steps against
# 60.4 % / 58.0 % for the average, 1000 episodes each).
# Deviations from seed 002, each because the plain set-up learned less within a CPU budget:
#  - action_repeat: 4, the frame skip of Atari DQN (Mnih et al. 2015): each chosen action is held
#    for 4 cycles, a 4x shorter horizon in decisions (0.3 % greedy after 300K one-cycle steps);
#  - gamma 0.95 per 4-cycle step and n-step returns (3 steps = 12 cycles): a no-op's gap to the
#    right action is (1 - gamma^n) V, so a lower gamma widens it (gamma 0.99 with advantage
#    learning 0.9 and epsilon to 0.01: 17.6 % greedy; README lists the variants);
#  - epsilon falls to 0.05, not 0.01: at 0.01 the training-time rate falls after epsilon reaches
#    its floor (83-87 % at 60K steps, 62-70 % at 80K), probably because the deadlocks then fill
#    the replay;
#  - Double DQN with a dueling head and a Polyak target (tau 0.01), as dqn_1v0.yaml found for the
#    goal reward (seed 002: DQN, hard target);
#  - rewards scaled by 1e-3 for the learner (as in dqn_1v0.yaml); reported returns stay in env units;
#  - replay 50,000 transitions (seed 002: 120,000) to keep the replay (~0.7 GB) small; 32
#    vectorised envs, four updates of batch 32 per vectorised step, lr 2.5e-4 with Adam
#    (seed 002: 2e-3);
#  - the small_cnn torso (half the conv widths): on a 2-core CPU it keeps a run to minutes. On a
#    GPU, set network.torso: nature_cnn for seed 002's network;
#  - no legal-action mask (action_mask: false), as in seed 002: with seed 004's mask (kickable ->
#    SHOOT / DRIBBLE, else MOVE) a uniformly random legal policy already scores ~98 % on 1v0, so the
#    target would say nothing. Without it a uniformly random policy scores ~55-64 % (the rest run
#    out of time), so >= 80 % has to be learned.
env:
  scenario: 1v0
  overrides: {obs: pixels, actions: high_level, action_set: seed002, action_mask: false, reward: seed002,
              action_repeat: 4}
algo:
  name: dqn
  double: true
  dueling: true
  gamma: 0.95
  lr: 2.5e-4
  batch_size: 32
  buffer_size: 50000
  learning_starts: 5000
  train_every: 1
  gradient_steps: 4
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  frame_stack: 4
  n_step: 3
  policy_average: 0.001
  network: {torso: small_cnn, hidden: [512]}
  epsilon: {schedule: linear, start: 1.0, end: 0.05, steps: 60000}
train:
  seeds: 2
  num_envs: 32
  total_env_steps: 320000
  chunk_env_steps: 20000
  eval_episodes: 1000
  eval_max_steps: 1000
  checkpoint_every: 100
