# Seed 003's go-to-ball skill learned by gradients through the simulator (issue 20; the analytic
# policy gradient, jaxsoccer.algos.apg): the same task, spawn and success rule as
# skill_go_to_ball_ddpg.yaml; HFO's continuous DASH (power, direction: actions 'dash'), the env
# built differentiable, and the smooth approach_ball reward (metres gained toward the ball per
# cycle, + 1 on success) as the surrogate of the kickable gate. Every iteration rolls the 256 envs
# 32 cycles on and takes one Adam step along the gradient of that segment's return. The polar
# head executes the policy's 2-vector as (power = its length, direction = its angle): the direct
# (power, direction) head stalls at power 0, where a dash has no direction to learn (measured:
# 25 % success against 100 %); the inputs are mapped to [-1, 1] from the observation bounds
# (unscaled, the 125 m distance feature made the return change sign within 0.01 of a parameter step).
env:
  scenario: skill_go_to_ball
  overrides: {actions: dash, differentiable: true, reward: approach_ball}
algo:
  name: apg
  gamma: 0.99
  actor_lr: 1.0e-3
  max_grad_norm: 1.0
  actor: {hidden: [64, 64]}
  noise: {kind: gaussian, sigma: 0.1}
  normalise_obs: true
  apg: {horizon: 32, head: polar}
  learning_starts: 0
train:
  seeds: 1
  num_envs: 256
  total_env_steps: 300000
  chunk_env_steps: 32768
  eval_episodes: 1000
  eval_max_steps: 400
  checkpoint_every: 2
