# agents/configs/ppo_hard_id.yml with the reward relative to its base's (reward_relative_to_base):
# each step's reward less that of a shadow robot that smc_eso_id_hard alone steps on the same
# episode, so the return no longer varies with the episode's mass, delay, wrench, payload change
# and sensor noise, only with what the residual does. Train, bounded by steps
# (docs/hard_residuals.md):
#   python -m agents.train --algo ppo --config agents/configs/ppo_hard_id_relative.yml --seed 0 \
#       --total-timesteps 12000000 --out runs/hard_id_relative_12m_s0 --no-progress-bar
algo: ppo
policy: MlpPolicy
total_timesteps: 4000000
n_envs: 1024
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08
checkpoint_every: 1000000
env:
  task: random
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
  history_length: 8         # 8 × (3 + 3) more observation entries
  chatter_weight: 3.0
  slack_weight: 20.0        # weight of the share of physics steps with a slack cable
  action_weight: 0.3
  smooth_weight: 30.0
  sigma_pos: [0.0003, 0.003]  # the base tracks to 0.1-0.3 mm
  sigma_phi: [0.0005, 0.005]
  reward_relative_to_base: true  # the reward less the base controller's alone on the same episode
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
hyperparameters:
  learning_rate: lin_5e-4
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
