# ppo_realistic_relative.yml with action_weight 1.0 instead of 0.3: a residual that does not pay
# is pulled harder to zero. Its time-to-quality against target (b), over seeds 0-7:
#   python -m agents.time_to_quality --config agents/configs/ppo_realistic_relative_aw1.yml \
#       --seeds 0-7 --out runs/ttq_relative_aw1 --screen-episodes 100 \
#       --table docs/data/time_to_quality_relative_aw1.md
# Reached in 6 of 8 seeds (median 0.76 min of learning), where the weight was chosen; on seeds
# 8-15 (--table docs/data/time_to_quality_relative_aw1_seeds8-15.md) in 5 of 8 (median 1.36
# min): docs/performance.md, "A reward relative to the base".
algo: ppo
policy: MlpPolicy
total_timesteps: 4000000
n_envs: 2048
torch_threads: 1
init_log_std: -4.0          # initial exploration std 0.018 (0.018 m/s² of residual)
checkpoint_every: 250000
env:
  task: random
  mass: [1.0, 4.0]          # covers evaluation at 1.5-3.5 kg with the +-0.5 kg payload change
  plant: elastic
  randomize: full
  base: smc_integral        # a zero residual is smc_integral_floor
  integral_gain: 40.0       # the tuned default (docs/results.md, "Tuning the integral SMC")
  tension_min: 12.5         # N, smc_integral_floor's floor (agents.tune_tension)
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action
  chatter_weight: 5.0
  observe_base_command: true
  action_weight: 1.0        # weight of |residual|² in the reward
  smooth_weight: 30.0       # weight of |a - a_prev|² in the reward
  sigma_pos: [0.001, 0.01]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.002, 0.02]  # narrow and wide orientation widths, rad
  reward_relative_to_base: true  # the reward less the base controller's alone on the same episode
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
hyperparameters:
  learning_rate: lin_1.5e-3 # linear decay to 0 at total_timesteps
  n_steps: 16
  batch_size: 4096
  n_epochs: 2
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
