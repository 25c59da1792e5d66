# Seed 003's shoot-to-goal skill with DDPG (issue 20): the ball kickable at a random point within
# 30 m of the goal (skill_shoot_to_goal: empty goal, 100 cycles; a miss ends the trial when the
# ball leaves the HFO area). Observation: seed 003's eq. 3.11 (ball position and velocity in the
# body frame, the ball's distance to the goal centre, sin / cos of the directions of both posts),
# mapped from its bounds to [-1, 1] at the networks' input. Actions: HFO's low-level parameterised
# DASH / TURN / TACKLE / KICK (P-DDPG). Reward: ball_to_goal (the metres the ball came closer to the
# goal centre each cycle, + 1 on a goal), not seed 003's eqs. 3.13-3.15, whose face-goal term's
# alpha and beta the seed does not define (spec hfo.md, seeds table). 1.2M env steps: greedy
# goals 9.0 % after 300K, 50.5 % after 1.2M (one seed each, 1000 trials).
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
  learning_starts: 10000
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
