# The realistic plant's residual over the integral SMC with a 12.5 N planning floor (the
# tension-aware baseline smc_integral_floor, which keeps every cable taut: docs/tension.md),
# laid out for throughput: 1024 envs per vector step, rollouts of 32 steps (32,768 agent steps),
# 4 epochs of minibatches of 4,096, so that most of the wall time goes to the simulator rather
# than to per-call overheads and gradient steps (docs/performance.md, "A faster PPO config";
# `python -m agents.bench --compare agents/configs/ppo_realistic_basecmd_lin.yml,agents/configs/ppo_realistic_fast.yml`).
# Its time-to-quality against target (b), over seeds 0-7:
#   python -m agents.time_to_quality --config agents/configs/ppo_realistic_fast.yml \
#       --seeds 0-7 --out runs/ttq_fast --table docs/data/time_to_quality_fast.md
# reached in 0 of 8 seeds within the 4 M steps (0.91-1.15 min of learning each on a 2-vCPU
# machine); seed 0's checkpoints have no slack episode and miss the position bound (strictly less
# error than smc_integral) in 2 to 5 of 6 cells (docs/performance.md, "Time-to-quality").
algo: ppo
policy: MlpPolicy
total_timesteps: 4000000
n_envs: 1024
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08 (0.08 m/s² of residual)
checkpoint_every: 1000000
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
  action_weight: 0.3        # weight of |residual|² in the reward
  smooth_weight: 30.0       # weight of |a - a_prev|² in the reward
  sigma_pos: [0.001, 0.01]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.002, 0.02]  # narrow and wide orientation widths, rad
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
hyperparameters:
  learning_rate: lin_5e-4   # linear decay to 0 at total_timesteps
  n_steps: 32
  batch_size: 4096
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
