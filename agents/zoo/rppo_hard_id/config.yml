algo: rppo
policy: MlpLstmPolicy
total_timesteps: 12000000
n_envs: 256
torch_threads: 1
init_log_std: -2.5
checkpoint_every: 1000000
env:
  task: random
  mass: [1.5, 3.5]
  plant: elastic
  randomize: hard
  base: smc
  sliding_slope: [20.0, 5.0, 20.0]
  switching_gain: [8.0, 5.0, 8.0]
  boundary_layer: [0.4, 0.1, 0.4]
  observer_bandwidth: 80.0
  observer_bandwidth_heavy: 320.0
  observer_schedule_masses: [1.6, 2.0]
  observer_delay: 0.003
  observer_delay_dither: 0.05
  friction_compensation: 0.025
  tension_min: 12.0
  action: residual
  residual_scale: [1.0, 1.0, 6.0]
  observe_base_command: true
  reward_relative_to_base: true
  chatter_weight: 3.0
  slack_weight: 20.0
  action_weight: 0.3
  smooth_weight: 30.0
  sigma_pos: [0.0003, 0.003]
  sigma_phi: [0.0005, 0.005]
vecnormalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0,
  gamma: 0.99}
hyperparameters:
  learning_rate: lin_5e-4
  n_steps: 64
  batch_size: 4096
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi: [64]
      vf: [64]
    activation_fn: tanh
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: true
seed: 2
