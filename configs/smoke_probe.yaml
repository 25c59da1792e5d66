# CLI smoke test on a probe MDP (tests/test_train_cli.py): runs end to end in seconds on CPU.
# probe/obs_action: two start states, reward +1 when the action equals the state, else -1.
env:
  scenario: probe/obs_action
  overrides: {num_agents: 2}
algo:
  name: dqn
  gamma: 0.9
  lr: 3.0e-3
  batch_size: 32
  buffer_size: 2048
  learning_starts: 128
  target_update: polyak
  tau: 0.05
  network: {hidden: [32]}
  epsilon: {schedule: linear, start: 1.0, end: 0.1, steps: 1000}
train:
  seeds: 2
  num_envs: 8
  total_env_steps: 2400
  chunk_env_steps: 800
  eval_episodes: 200
  eval_max_steps: 50
  checkpoint_every: 1
