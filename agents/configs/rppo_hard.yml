# A recurrent residual: sb3-contrib's RecurrentPPO (MlpLstmPolicy) over the integral SMC, on the
# env of agents/configs/ppo_realistic_tuned.yml (elastic cables under randomize "full"). The
# LSTM's state can carry what the episode so far says about the plant (load, cable stiffness,
# delay); the observation has no history of its own. PPO's settings are ppo_realistic_tuned's.
algo: rppo
policy: MlpLstmPolicy
total_timesteps: 20000000   # an upper bound; bound a run with --total-timesteps
n_envs: 16
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08 (0.4 m/s² of residual)
checkpoint_every: 1000000
env:
  task: random
  mass: [1.0, 4.0]
  plant: elastic
  randomize: full
  base: smc_integral       # a zero residual is smc_integral
  integral_gain: 40.0
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action
  smooth_weight: 30.0
  sigma_pos: [0.001, 0.01]
  sigma_phi: [0.002, 0.02]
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
    net_arch: {pi: [64], vf: [64]}   # after the LSTM
    activation_fn: tanh
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: true
