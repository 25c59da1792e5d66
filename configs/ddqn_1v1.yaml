# Double DQN against the scripted goalkeeper (seed 002's 1v1 setting: MOVE / SHOOT / DRIBBLE,
# seed 002's reward table). Comparison: the scripted agent2d offense scores 82.2 % in jaxsoccer's
# 1v1 (benchmarks/results/npc.json; real HFO 80.0 % with fullstate); seed 002 reports 66.7 %.
# Deviations: high-level features instead of pixels; rewards scaled by 1e-3 for the learner;
# a CPU-sized budget. No legal-action masks (seed 002 had none).
env:
  scenario: 1v1
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: dqn
  double: true
  gamma: 0.99
  lr: 5.0e-4
  batch_size: 64
  buffer_size: 120000
  learning_starts: 10000
  reward_scale: 0.001
  target_update: hard
  target_update_every: 1000
  network: {hidden: [256, 128]}
  epsilon: {schedule: linear, start: 1.0, end: 0.02, steps: 300000}
train:
  seeds: 2
  num_envs: 64
  total_env_steps: 1500000
  chunk_env_steps: 100000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
