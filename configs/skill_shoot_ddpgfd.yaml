# Seed 003's shoot-to-goal skill with DDPG from demonstrations (issue 20): the learner of
# skill_shoot_ddpg.yaml with 20,000 transitions of HFO's SHOOT (agent2d's shot planner through the
# smart kick, converted to the low-level TURN / KICK actions that send the same commands) in a store
# of their own, a quarter of every minibatch (algo.demonstrations; not counted in the budget).
# Measured (one seed, 2026-12-24): 1.9 % success against plain DDPG's 54.8 %: 94 % of SHOOT's steps
# are the TURN 0 HFO sends while the kicked ball rolls on (see the README's skill study).
env:
  scenario: skill_shoot_to_goal
algo:
  name: ddpg
  form: parameterised
  inverting_gradients: true
  normalise_obs: true
  gamma: 0.99
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
  batch_size: 256
  buffer_size: 200000
  learning_starts: 1000
  demonstrations: {behaviour: shoot, env_steps: 20000, prob: 0.25}
  gradient_steps: 2
  tau: 0.005
  actor: {hidden: [128, 128]}
  critic: {hidden: [128, 128]}
  noise: {kind: gaussian, sigma: 0.2}
train:
  seeds: 1
  num_envs: 64
  total_env_steps: 1200000
  chunk_env_steps: 60000
  eval_episodes: 1000
  eval_max_steps: 120
  checkpoint_every: 2
