# PPO residual over the boundary-layer SMC for the realistic plant: elastic cables and every
# imperfection of randomize="full" (noise, delay, friction, anchor errors, a step wrench, a
# payload change) drawn per episode, with the true mass in [1.5, 3.5] kg.
#
# How this was chosen: agents/configs/ppo.yml's action "residual_rate" collapses here (episode
# return 155 -> 55). 1.5M-step pilots (seed 0, torch_threads 1, rigid plant, one imperfection
# at a time on top of the mass range; TensorBoard rollout/ep_rew_mean) isolated the pose noise:
# with it the return fell 330 -> 160 and the policy wound the integrated residual up to its
# bound until the platform left the workspace; tension noise (332 -> 586), delay (325 -> 730),
# the step wrench (339 -> 567), the payload change (317 -> 730) and the parameter errors
# (322 -> 565) all trained. A lower learning rate (1e-4), smooth_weight 1.0 or 64 envs did not
# cure it; action "residual" (the network outputs the residual itself, so sensor noise is not
# integrated) trained under pose noise (327 -> 429) and on this full plant (175 -> 211). So this
# config is session 1's residual config (agents/zoo/ppo_residual_random) on the realistic plant.
# Over base smc (seed 1, 25 min, 15.8M steps) it trained (return 156 -> ~250) but lost to
# smc_integral under --condition full nearly everywhere (slack at 1.5 kg, 100 mm on a random
# reference at 3.5 kg). Over base smc_integral (this file; agents/zoo/ppo_integral_full, seed 1,
# 20M steps in 25 min) with residual_scale 5 the return only rose 408 -> ~450 and the residual
# wound up at 3.5 kg (2.8-3.5x smc_integral's error); residual_scale 1 (this file: the integral
# SMC already cancels the load, the residual only trims it, and a smaller full scale makes the
# network's output finer and its mistakes bounded) beat smc_integral at 2.5 and 3.5 kg and lost
# at 1.5 kg (seed 1, 16.6M steps in 20 min; shipped as agents/zoo/ppo_integral_full).
algo: ppo
policy: MlpPolicy
total_timesteps: 20000000   # an upper bound; give train a --max-minutes budget
n_envs: 16
torch_threads: 2
init_log_std: -2.5          # initial exploration std 0.08 (0.4 m/s² of residual)
checkpoint_every: 1000000
env:
  task: random
  mass_range: [1.5, 3.5]
  plant: elastic
  randomize: full
  base: smc_integral       # the strongest classical baseline: a zero residual is smc_integral
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action (default 5)
  smooth_weight: 1.0        # weight of |a - a_prev|² in the reward
  sigma_pos: [0.0003, 0.003]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.001, 0.01]    # narrow and wide orientation widths, rad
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
