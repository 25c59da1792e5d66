# Seed 001 (thesis), DDPG over the discrete defender set (argmax of the actor's 4 outputs; replay
# stores the 4-vector): a learning defender beside the scripted goalie against one scripted attacker
# (defense_1v2), seed 001's strict defense feature subset (10 + 3T + 2O + 1 = 16 high-level
# features), its defender actions {MOVE, GO_TO_BALL, DEFEND_GOAL, BLOCK} with the thesis'
# semantics, and its reward (-10 goal conceded, +10 captured or out of bounds).
# Metric: defense_success_rate (episodes not ending in a goal). Comparison: the scripted agent2d
# defender's success rate in the same setting, 1 - scripted 1v2 goal rate = 1 - 0.468 = 0.532
# (benchmarks/results/npc.json); the thesis' tables (modified full-field referee, 3000 episodes).
# Hyperparameters from seed 001: gamma 0.99, lr 1e-4, target update every 1000 steps, replay
# 100,000, batch 32, tau 0.01, action noise 0.1, 32 stacked states, actor 512-256-128,
# critic 512-256-128-1.
# Deviations: HFO's referee instead of the thesis' full-field one; rewards scaled by 0.1 for the
# learner (+-1); CPU-sized budget.
env:
  scenario: defense_1v2
  overrides: {obs: high_level, obs_subset: seed001_defense, actions: high_level, action_set: seed001_defense, reward: seed001_defense}
  defense: true
algo:
  name: ddpg
  form: discrete
  gamma: 0.99
  actor_lr: 1.0e-4
  critic_lr: 1.0e-4
  batch_size: 32
  buffer_size: 100000
  learning_starts: 5000
  frame_stack: 32
  reward_scale: 0.1
  tau: 0.01
  actor: {hidden: [512, 256, 128]}
  critic: {hidden: [512, 256, 128]}
  noise: {kind: gaussian, sigma: 0.1}
train:
  seeds: 3
  num_envs: 32
  total_env_steps: 1000000
  chunk_env_steps: 100000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
