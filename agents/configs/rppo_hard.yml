# A recurrent residual: sb3-contrib's RecurrentPPO (MlpLstmPolicy) over the observer SMC on the
# env of agents/configs/ppo_hard_eso.yml (the hard benchmark). The LSTM's state can carry what
# the episode so far says about the plant (load, cable stiffness, delay); the observation has no
# history of its own. Train, bounded by steps:
#   python -m agents.train --algo rppo --config agents/configs/rppo_hard.yml --seed 0
algo: rppo
policy: MlpLstmPolicy
total_timesteps: 3000000
n_envs: 16
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08 (0.08 m/s², m/s², rad/s² of residual at residual_scale 1)
checkpoint_every: 500000
env:
  task: random
  mass: [1.5, 3.5]          # the hard preset's 1.5-4.0 kg less its top, kept for evaluation
  plant: elastic
  randomize: hard
  base: smc                 # with the three options below, a zero action is smc_eso
  boundary_layer: 0.1
  observer_bandwidth: 80.0
  observer_delay: 0.0035
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action
  observe_base_command: true
  chatter_weight: 3.0
  slack_weight: 20.0        # weight of the share of physics steps with a slack cable
  action_weight: 0.3
  smooth_weight: 30.0
  sigma_pos: [0.0005, 0.005]  # the observer SMC tracks to about 0.5 mm: narrower widths
  sigma_phi: [0.001, 0.01]
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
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
    net_arch: {pi: [64], vf: [64]}   # after the LSTM
    activation_fn: tanh
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: true
