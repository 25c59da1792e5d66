# Seed 003's go-to-ball skill with DDPG from demonstrations (issue 20; DDPGfD-style replay burn-in,
# the thesis's own suggestion after DDPGfD and D4PG): the learner of skill_go_to_ball_ddpg.yaml, its
# demonstrations: 20,000 transitions of HFO's scripted GO_TO_BALL (Body_GoToPoint to the ball, converted
# to the low-level DASH / TURN actions that send the same commands), kept for the whole run in a store
# of their own; a quarter of every minibatch comes from it. The demonstrations are not counted in the
# 300,000-step budget; learning starts after 1,000 own steps. One-step returns: with algo.n_step: 5
# (the thesis's suggestion) the same run collapsed after 120K steps (70 % exploring success, then 0 %;
# 0 % greedy at the end), with 1-step returns it ended at 100 % (500 greedy episodes, one seed).
env:
  scenario: skill_go_to_ball
  overrides: {reward: approach_ball}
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
  demonstrations: {behaviour: go_to_ball, env_steps: 20000, prob: 0.25}
  gradient_steps: 2
  tau: 0.005
  actor: {hidden: [128, 128]}
  critic: {hidden: [128, 128]}
  noise: {kind: gaussian, sigma: 0.2}
train:
  seeds: 1
  num_envs: 64
  total_env_steps: 300000
  chunk_env_steps: 30000
  eval_episodes: 500
  eval_max_steps: 400
  checkpoint_every: 2
