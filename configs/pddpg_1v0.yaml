# Hausknecht & Stone's parameterised-action DDPG on HFO's low-level actions (DASH, TURN, TACKLE,
# KICK with their continuous parameters) in 1v0, low-level features (59), their shaped reward
# (decrease of agent-ball distance + 1 on the first kickable + 3 x decrease of ball-goal distance
# + 5 on a goal, metres). The actor outputs one score per action type and all six parameters; the
# critic sees the whole actor output; bounded parameters use inverting gradients.
# Deviations: smaller networks (theirs: 1024-512-256-128) and a CPU-sized budget; Gaussian
# exploration noise on the actor output instead of their epsilon-greedy random actions.
env:
  scenario: 1v0
  overrides: {obs: low_level, actions: low_level, reward: hausknecht}
algo:
  name: ddpg
  form: parameterised
  inverting_gradients: true
  gamma: 0.99
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
  batch_size: 64
  buffer_size: 200000
  learning_starts: 10000
  tau: 0.001
  actor: {hidden: [256, 128]}
  critic: {hidden: [256, 128]}
  noise: {kind: gaussian, sigma: 0.2}
train:
  seeds: 3
  num_envs: 32
  total_env_steps: 2000000
  chunk_env_steps: 200000
  eval_episodes: 1000
  eval_max_steps: 2000
  checkpoint_every: 2
