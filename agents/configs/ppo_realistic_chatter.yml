# Fine-tuning of a run of agents/configs/ppo_realistic.yml with the chattering penalty: this
# file is agents/configs/ppo_realistic.yml plus env.chatter_weight 10. Train it from such a run
# (seed 1's checkpoint at step 10002432 is the policy called ppo_integral_full below):
#   python -m agents.train --algo ppo --task random --config agents/configs/ppo_realistic.yml \
#       --seed 1 --total-timesteps 10002432 --out runs/ppo_integral_full
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_chatter.yml \
#       --seed 2 --init-from runs/ppo_integral_full --trust-pickle --max-minutes 10
# How this was chosen: ppo_integral_full meets target (b) in 4 of 6 cells even on
# 1000 episodes per cell, missing both 3.5 kg cells by 0.1-0.2 % more chattering than
# smc_integral. Fine-tuning it 10 min (two runs at a time, torch_threads 1) with
# chatter_weight 3, 5 and 10 (seed 2) and 10 (seed 3); every checkpoint judged by
# agents.select on 300 episodes from seed 5000 (cells met, best checkpoint):
#   chatter_weight 3, seed 2     3 of 6 (every checkpoint)
#   chatter_weight 5, seed 2     5 of 6 at 3.0 M steps; 4 of 6 on the test set below
#   chatter_weight 10, seed 2    5 of 6 at 7.0 M steps; 5 of 6 on the test set below
#   chatter_weight 10, seed 3    4 of 6 at 1.0 M steps
# (test set: 1000 episodes per cell from seed 2000; the source policy: 4 of 6 on both sets).
# The superseded ppo_integral_full_chatter is the seed-2, weight-10 run's 7.0 M-step checkpoint.
# Judged the same way: weight 10, seed 4: 5 of 6 at 1.0 M steps (worst ratio
# 1.003, which the rule would prefer), 4 of 6 on the test set; weight 3 for 8 min from
# ppo_integral_full_chatter (seed 4): 5 of 6 at 2.0 M steps, 5 of 6 on the test set.
# Every 5-cell result on the test set misses random references at 2.5 kg (1.4-1.5 % more error).
# Two more (validation only, as neither beats 5 cells there): the reward without the penalty
# for 8 min from ppo_integral_full_chatter (seed 5): 4 of 6 at best; weight 10 at learning rate
# 1e-4 from ppo_integral_full (seed 2): 4 of 6 at best.
algo: ppo
policy: MlpPolicy
total_timesteps: 20000000   # an upper bound; bound a run with --total-timesteps
n_envs: 16
torch_threads: 1   # trained beside another run
init_log_std: -2.5          # initial exploration std 0.08 (0.08 m/s², m/s², rad/s² of residual at residual_scale 1)
checkpoint_every: 1000000
env:
  task: random
  mass: [1.0, 4.0]   # covers evaluation at 1.5-3.5 kg with the +-0.5 kg payload change
  plant: elastic
  randomize: full
  base: smc_integral       # a zero residual is smc_integral
  integral_gain: 6.25      # the gain its runs trained over (the env's default is 40)
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action (default 5)
  smooth_weight: 30.0       # weight of |a - a_prev|² in the reward
  chatter_weight: 10.0      # weight of the step's motor-torque variation (N·m)
  sigma_pos: [0.001, 0.01]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.002, 0.02]  # narrow and wide orientation widths, rad
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
hyperparameters:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
