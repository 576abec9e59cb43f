# PPO residual over the integral SMC (base smc_integral) for the realistic plant: elastic
# cables and every imperfection of randomize="full" (noise, delay, friction, anchor errors, a
# step wrench, a payload change) drawn per episode, with the true mass in [1.0, 4.0] kg.
#
# How this was chosen: agents/configs/ppo.yml's action "residual_rate" collapses here (episode
# return 155 -> 55). 1.5M-step runs (seed 0, torch_threads 1, rigid plant, one imperfection
# at a time on top of the mass range; TensorBoard rollout/ep_rew_mean) isolated the pose noise:
# with it the return fell 330 -> 160 and the policy wound the integrated residual up to its
# bound until the platform left the workspace; tension noise (332 -> 586), delay (325 -> 730),
# the step wrench (339 -> 567), the payload change (317 -> 730) and the parameter errors
# (322 -> 565) all trained. A lower learning rate (1e-4), smooth_weight 1.0 or 64 envs did not
# cure it; action "residual" (the network outputs the residual itself, so sensor noise is not
# integrated) trained under pose noise (327 -> 429) and on this full plant (175 -> 211). So this
# config is the residual config of the superseded ppo_residual_random on the realistic plant.
# Over base smc (seed 1, 25 min, 15.8M steps) it trained (return 156 -> ~250) but lost to
# smc_integral under --condition full nearly everywhere (slack at 1.5 kg, 100 mm on a random
# reference at 3.5 kg). Over base smc_integral (this file, seed 1,
# 20M steps in 25 min) with residual_scale 5 the return only rose 408 -> ~450 and the residual
# wound up at 3.5 kg (2.8-3.5x smc_integral's error); residual_scale 1 (this file: the integral
# SMC already cancels the load, the residual only trims it, and a smaller full scale makes the
# network's output finer and its mistakes bounded) beat smc_integral at 2.5 and 3.5 kg and lost
# at 1.5 kg (seed 1, 16.6M steps in 20 min).
#
# That run loses at 1.5 kg through a few episodes with a step wrench or payload change, where
# the error reaches 5-15 mm and the residual makes it worse. Two causes, two settings: a wide
# reward width of 3 mm gives no gradient at such errors, so sigma_pos/sigma_phi are the env's defaults
# (1 and 10 mm, 2 and 20 mrad); and the payload change (+-0.5 kg) takes an evaluation at 1.5 kg
# down to 1.0 kg, the edge of a [1.5, 3.5] range, so the mass range is [1.0, 4.0]. Runs, each
# 20 min beside another (torch_threads 1, seed 1), checked on episodes the benchmark does not
# use (30 from seed 100, --condition full, circle and random at 1.5/2.5/3.5 kg; rmse_pos and
# chattering as ratios of smc_integral's; target (b) asks < 1 and <= 1):
#   sigma_pos 0.3/3 mm, mass [1.5, 3.5]     rmse 0.91-1.27, cells met 1 of 6
#   widths only                             rmse 0.76-1.02, met 1 (chattering +1-2 %)
#   widths + mass [1, 4], smooth_weight 1   rmse 0.44-1.03, met 1 (chattering +1-6 %)
#     smooth_weight 3                       rmse 0.62-1.05, met 2
#     smooth_weight 10                      rmse 0.56-1.01, met 2
#     smooth_weight 30 (this file)          rmse 0.61-1.03, met 3: circle 1.5/2.5, random 1.5
#       (seeds 2 and 3:                     rmse 0.84-1.10 and 0.67-1.03, met 1 and 2)
#     smooth_weight 100                     rmse 0.68-1.04, met 3
#     smooth 1 + action_filter_time 0.1 s   rmse 0.76-1.05, met 1; 0.2 s: 0.66-1.16, met 2
# The filter cuts the command's variation 8x but not the extra chattering: a constant residual
# toward the true load raises smc_integral's chattering too (docs/results_superseded.md,
# "Cancelling the load raises the chattering"), so it comes from the correction itself. The superseded
# ppo_integral_full is the weight-30 run's 10.0M-step checkpoint, chosen by agents.select on 30
# episodes from seed 200.
# The env's chatter_weight on top of this file (20 min each, two at a time,
# seed 1; final models on 30 episodes from seed 200, ratios to smc_integral):
#   chatter_weight 1    rmse 0.60-0.99, chattering 0.96-1.03, met 4
#   chatter_weight 3    rmse 0.57-1.06, chattering 0.99-1.01, met 1
#   chatter_weight 10   rmse 0.89-1.85, chattering 0.82-1.00, met 2
#   chatter_weight 30   rmse 0.90-1.66, chattering 0.74-0.99, met 1
# Large weights buy chattering with error (the push away from the load), so this file has none.
# agents/configs/ppo_realistic_chatter.yml fine-tunes a run of this file with chatter_weight
# instead (--init-from).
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
  integral_gain: 6.25      # the gain this file's runs trained over (the env's default is 40)
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action (default 5)
  smooth_weight: 30.0       # weight of |a - a_prev|² in the reward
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
