# agents/configs/ppo_realistic.yml over the tuned integral SMC (integral_gain 40, the env's
# default; ppo_realistic.yml keeps the 6.25 its runs trained over).
# Everything else is that file's: its header says how it was found.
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
  integral_gain: 40.0      # the tuned default (docs/results.md, "Tuning the integral SMC")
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
