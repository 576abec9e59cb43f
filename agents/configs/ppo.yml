# PPO residual over the boundary-layer SMC, trained on random references with the true mass
# drawn from [1.5, 3.5] kg each episode (the controller assumes 2.5 kg).
#
# How these were found: SB3's PPO defaults for continuous control (rl-zoo3 style: tanh 64x64
# networks, GAE 0.95, clip 0.2, 10 epochs), with a rollout of 16 envs x 256 steps and
# minibatches of 1024, which keep 2 CPU cores busy (about 12k steps/s on an idle machine). Then
# 5-minute runs (seed 0, evaluated on circle/random/custom at 1.5/2.5/3.5 kg) against the env's
# default reward chose the env options below: with smooth_weight 0.01 the policy chattered at
# the nominal mass (20x SMC's torque variation); smooth_weight 1.0 removed that; the narrower
# reward widths (0.3/3 mm, 1/10 mrad) kept the off-nominal gain (rmse 2.7 mm -> 0.4-0.9 mm)
# and improved the nominal circle; init_log_std -2.5 (std 0.08, 0.4 m/s² of residual) keeps
# training rollouts close to the SMC. Not tuned: learning rate, network size, gamma.
# Then the action: with action "residual" the network must output the load-error compensation
# exactly, and at 2.5 kg it adds ~0.1 mm of its own error. action "residual_rate" (the network
# sets the residual's rate; the env integrates it) halves the error at 1.5/3.5 kg in 8-minute
# runs (random 0.34 -> 0.19 mm, custom 0.48 -> 0.16 mm, same seed and budget), and
# smooth_weight 0.1 on the rate cuts the extra chattering from +40-60 % to +20-35 % at equal
# error (rates of 0.02 and 0.05 per step and init_log_std -1.5 and -2.5 do about as well).
# 3M-step runs (seed 0, torch_threads 1, evaluated over t >= 2 s where the circle's
# approach is over): every policy keeps a floor of about 0.1-0.2 mm at every mass, where the SMC
# has 0.001-0.004 mm at 2.5 kg. Narrower reward widths (0.1 mm, 0.3 mrad) raise it to
# 0.3-0.45 mm; per-axis residual_scale (1, 5, 1) move it both ways (0.07-0.25 mm against
# 0.09-0.23 mm); a 128x128 network learns no faster; initial pose offsets of up to
# (0.2 m, 0.2 m, 0.1 rad), to teach the circle's approach, cut the circle's error over t >= 1 s
# by 15-25 % but raised it on random and custom references; none of these is in this file
# (docs/results.md, "What target (a) asks").
algo: ppo
policy: MlpPolicy
total_timesteps: 20000000   # an upper bound; give train a --max-minutes budget
n_envs: 16
torch_threads: 2
init_log_std: -2.5          # initial exploration std 0.08 of the rate (0.02 m/s² per step)
checkpoint_every: 1000000
env:
  task: random
  mass: [1.5, 3.5]
  base: smc
  action: residual_rate     # the action moves the residual; the env integrates it
  residual_rate: 5.0        # full scales per second at |a| = 1 (0.05 per 10 ms step)
  smooth_weight: 0.1        # weight of |a|² (the residual's rate) in the reward
  sigma_pos: [0.0003, 0.003]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.001, 0.01]    # narrow and wide orientation widths, rad
vecnormalize:
  norm_obs: true
  norm_reward: true         # rewards are normalised (by a running std of the return)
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
