algo: ppo
policy: MlpPolicy
total_timesteps: 3000000
n_envs: 16
torch_threads: 1
init_log_std: -2.5
checkpoint_every: 500000
env:
  task: random
  mass: [1.0, 4.0]
  plant: elastic
  randomize: full
  base: smc_integral
  integral_gain: 40.0
  action: residual
  residual_scale: 1.0
  pretension: 20.0
  slack_weight: 50.0
  chatter_weight: 3.0
  observe_base_command: true
  action_weight: 0.3
  smooth_weight: 30.0
  sigma_pos: [0.001, 0.01]
  sigma_phi: [0.002, 0.02]
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0,
  gamma: 0.99}
hyperparameters:
  learning_rate: lin_3e-4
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
    net_arch:
      pi: [64, 64]
      vf: [64, 64]
    activation_fn: tanh
seed: 1
