# PQN (Gallici et al., ICLR 2025) on seed 002's task: 1v0, high-level features and actions, no masks.
# Same env, actions and rewards as dqn_1v0.yaml; no replay and no target network: rollouts of
# 16 steps of 512 envs, Q(lambda) returns, 2 passes of 8 minibatches each, LayerNorm MLP.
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
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 200000}
  pqn: {lam: 0.65, rollout_steps: 16, epochs: 2, minibatches: 8}
train:
  seeds: 1
  num_envs: 512
  total_env_steps: 1000000
  chunk_env_steps: 49152
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 4
