# agents/configs/rppo_hard_id.yml on faster random references: sinusoids up to 0.5 Hz instead
# of 0.3 (the bounds on speed 5/3 and on acceleration 25/9 times the default's), so that
# training covers speeds like the fast figure-eight's without its shape. Validation
# (agents.select) keeps the default references. Train, bounded by steps (docs/hard_residuals.md):
#   python -m agents.train --algo rppo --config agents/configs/rppo_hard_id_fast.yml --seed 0 \
#       --out runs/rppo_hard_id_fast_12m_s0 --no-progress-bar
algo: rppo
policy: MlpLstmPolicy
total_timesteps: 12000000
n_envs: 256
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08
checkpoint_every: 1000000
env:
  task: random
  random_max_frequency: 0.5  # Hz
  mass: [1.5, 3.5]          # the hard preset's 1.5-4.0 kg less its top, kept for evaluation
  plant: elastic
  randomize: hard
  base: smc                 # with the ten options below, a zero action is smc_eso_id_hard
  sliding_slope: [20.0, 5.0, 20.0]     # 1/s
  switching_gain: [8.0, 5.0, 8.0]      # m/s², m/s², rad/s²: seed eq. (36)'s, 4 times in x and φ
  boundary_layer: [0.4, 0.1, 0.4]      # m/s, m/s, rad/s
  observer_bandwidth: 80.0             # rad/s, up to an estimated 1.6 kg
  observer_bandwidth_heavy: 320.0      # rad/s, from an estimated 2 kg
  observer_schedule_masses: [1.6, 2.0] # kg
  observer_delay: 0.003                # s, until the delay is identified
  observer_delay_dither: 0.05          # m/s²
  friction_compensation: 0.025         # N·m per drum
  tension_min: 12.0                    # N, the distribution's floor
  action: residual
  residual_scale: [1.0, 1.0, 6.0]  # m/s², m/s², rad/s² per unit action
  observe_base_command: true
  reward_relative_to_base: true   # each step's reward less the base-alone shadow's
  chatter_weight: 3.0
  slack_weight: 20.0        # weight of the share of physics steps with a slack cable
  action_weight: 0.3
  smooth_weight: 30.0
  sigma_pos: [0.0003, 0.003]  # the base tracks to 0.1-0.3 mm
  sigma_phi: [0.0005, 0.005]
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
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
    net_arch: {pi: [64], vf: [64]}   # after the LSTM
    activation_fn: tanh
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: true
