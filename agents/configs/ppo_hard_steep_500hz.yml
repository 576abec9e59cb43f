# agents/configs/ppo_hard_steep_wide.yml with the agent acting at 500 Hz (agent_dt 2 ms, every
# second tick of the 1 kHz observer loop), a smoothness weight of 6 (the per-step penalty comes
# five times as often) and a learning rate of 3·10⁻⁴. docs/hard_residuals.md reports its run. Train,
# bounded by steps:
#   python -m agents.train --algo ppo --config agents/configs/ppo_hard_steep_500hz.yml --seed 0 \
#       --out runs/hard_500_s0 --no-progress-bar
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
  base: smc                 # with the five options below, a zero action is smc_eso_steep_hard
  sliding_slope: [20.0, 5.0, 20.0]     # 1/s
  switching_gain: [8.0, 5.0, 8.0]      # m/s², m/s², rad/s²: seed eq. (36)'s, 4 times in x and φ
  boundary_layer: [0.4, 0.1, 0.4]      # m/s, m/s, rad/s
  observer_bandwidth: 80.0
  observer_delay: 0.0035
  action: residual
  residual_scale: [0.5, 0.5, 3.0]  # m/s², m/s², rad/s² per unit action
  observe_base_command: true
  history_length: 8         # 8 × (3 + 3) more observation entries
  chatter_weight: 3.0
  slack_weight: 20.0        # weight of the share of physics steps with a slack cable
  action_weight: 0.3
  smooth_weight: 6.0
  agent_dt: 0.002
  sigma_pos: [0.0003, 0.003]  # the base tracks to 0.3-0.6 mm
  sigma_phi: [0.0005, 0.005]
vecnormalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
hyperparameters:
  learning_rate: lin_3e-4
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
