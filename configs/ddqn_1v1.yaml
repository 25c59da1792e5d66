# Double DQN against the scripted goalkeeper (seed 002's 1v1 setting: MOVE / SHOOT / DRIBBLE,
# seed 002's reward table). Comparison: the scripted agent2d offense scores 82.2 % in jaxsoccer's
# 1v1 (benchmarks/results/npc.json; real HFO 80.0 % with fullstate); seed 002 reports 66.7 %.
# Deviations: high-level features instead of pixels; rewards scaled by 1e-3 for the learner;
# a CPU-sized budget. No legal-action masks (seed 002 had none). Learner settings as dqn_1v0.yaml
# (Polyak target, 4 updates of batch 64 per vectorised step of 32 envs), which learned far more per
# env step there than hard target copies with one update per step.
env:
  scenario: 1v1
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  double: true
  gamma: 0.99
  lr: 5.0e-4
  batch_size: 64
  buffer_size: 200000
  learning_starts: 10000
  train_every: 1
  gradient_steps: 4
  reward_scale: 0.001
  target_update: polyak
  tau: 0.01
  network: {hidden: [256, 256]}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 300000}
train:
  seeds: 1
  num_envs: 32
  total_env_steps: 1000000
  chunk_env_steps: 50000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
