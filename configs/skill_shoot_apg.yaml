# Seed 003's shoot-to-goal skill learned by gradients through the simulator (issue 20; the
# analytic policy gradient, jaxsoccer.algos.apg): the task of skill_shoot_ddpg.yaml with HFO's
# continuous KICK (power, direction relative to the body: actions 'kick'; sent only while the ball
# is kickable, as HFO's client does), the env built differentiable, and the smooth ball_to_goal
# reward (the metres the ball came closer to the goal centre each cycle, + 1 on a goal) as the
# surrogate of the goal indicator. The polar head executes the policy's 2-vector as (power = its
# length, direction = its angle). 64-cycle segments cover a kick and the ball's run to the goal
# line for most trials (a trial that a segment boundary cuts gives no gradient to its kick).
# actor_lr 3e-3: 300K env steps, 1000 greedy trials: 1e-3 scored 20.7 %, 3e-3 73.1 %, 1e-2 (600K) 62.0 %.
# KICK alone cannot turn or dribble: a ball behind the body kicks weakly (rcssserver's kick
# effectiveness), and a full-power kick aimed at the goal centre scores in 447 of 512 starts.
env:
  scenario: skill_shoot_to_goal
  overrides: {actions: kick, differentiable: true}
algo:
  name: apg
  gamma: 0.99
  actor_lr: 3.0e-3
  max_grad_norm: 1.0
  normalise_obs: true
  actor: {hidden: [64, 64]}
  noise: {kind: gaussian, sigma: 0.1}
  apg: {horizon: 64, head: polar}
  learning_starts: 0
train:
  seeds: 1
  num_envs: 256
  total_env_steps: 300000
  chunk_env_steps: 32768
  eval_episodes: 1000
  eval_max_steps: 120
  checkpoint_every: 2
