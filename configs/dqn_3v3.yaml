# Seed 004 3v3: DQN with one learning attacker and two scripted teammates against three scripted defenders
# (goalie + two field players), full-state low-level features, seed 004's masked action set
# {MOVE, SHOOT, PASS x2, DRIBBLE, GO_TO_BALL, REORIENT}, reward +1000 goal / -1000 other end / -1 step.
# Seed 004 reached about 27 % (full state); three scripted attackers score 44.1 % here (npc.json).
# Hyperparameters from seed 004: lr 2.5e-4, gamma 0.99, batch 32, one update per step, He init,
# 256-64 MLP, epsilon linearly 1.0 -> 0.01.
# Deviations: CPU-sized budget (epsilon annealed over 1M steps instead of 5M); rewards scaled by
# 1e-3 for the learner; the target net is copied every 2000 updates (seed 004: every 75 episodes,
# about 7,500 env steps, i.e. ~235 updates of 32 envs -- one copy per 2000 updates is about 64,000
# env steps here, where one update serves 32 env steps).
env:
  scenario: 3v3
  overrides: {obs: low_level, actions: high_level, action_set: seed004, reward: seed004}
algo:
  name: dqn
  gamma: 0.99
  lr: 2.5e-4
  batch_size: 32
  buffer_size: 200000
  learning_starts: 10000
  reward_scale: 0.001
  target_update: hard
  target_update_every: 2000
  network: {hidden: [256, 64], init: he}
  epsilon: {schedule: linear, start: 1.0, end: 0.01, steps: 1000000}
train:
  seeds: 2
  num_envs: 32
  total_env_steps: 3000000
  chunk_env_steps: 200000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
