# PQN (Gallici et al., ICLR 2025) on seed 002's task: 1v0, high-level features and actions, no masks.
# Same env, actions and rewards as dqn_1v0.yaml (goal +1 after reward_scale); no replay and no target
# network: rollouts of 16 steps of 2048 envs, Q(lambda) returns (lambda 0.9), 2 passes of 32
# minibatches of 1024 over each rollout, LayerNorm MLP 128-128.
# Tried (1M-2M env steps, 1 seed each, greedy over 1000 episodes): lambda 0.65 vs 0.9, epsilon over
# 200K vs 400K steps, gamma 0.99 / 0.995 / 0.999, lr 5e-4 vs 1e-3, 512 vs 2048 envs: every run that
# learned plateaued at 87-93 % greedy, its failures out of bounds (shots from afar: HFO's own
# SHOOT-when-kickable policy scores 92.8 % on the real server, with 7 % out of bounds).
env:
  scenario: 1v0
  overrides: {obs: high_level, actions: high_level, action_set: seed002, action_mask: false, reward: seed002}
algo:
  name: pqn
  gamma: 0.99
  lr: 5.0e-4
  loss: mse
  max_grad_norm: 10.0
  learning_starts: 0
  reward_scale: 0.001
  network: {hidden: [128, 128]}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 300000}
  pqn: {lam: 0.9, rollout_steps: 16, epochs: 2, minibatches: 32}
train:
  seeds: 1
  num_envs: 2048
  total_env_steps: 2000000
  chunk_env_steps: 98304
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 5
