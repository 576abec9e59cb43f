# A residual over the steep observer SMC (smc_eso_steep = smc_eso:120/0.05/1/10/2: the
# boundary-layer SMC with, in x and φ, surface slope 10 1/s and twice seed eq. (36)'s switching
# gain and boundary layer, and an extended-state observer of bandwidth 120 rad/s assuming 1 ms of
# measurement delay; docs/tension.md) on the realistic plant, with the pretension action entry
# (up to 10 N more on the 5 N planning floor) and the slack-time reward term. Train, bounded by steps:
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_eso_taut.yml --seed 0 \
#       --out runs/eso_taut_s0 --no-progress-bar
algo: ppo
policy: MlpPolicy
total_timesteps: 4000000
n_envs: 1024
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08
checkpoint_every: 1000000
env:
  task: random
  mass: [1.0, 4.0]          # covers evaluation at 1.5-3.5 kg with the +-0.5 kg payload change
  plant: elastic
  randomize: full
  base: smc                 # with the five options below, a zero action is smc_eso_steep
  sliding_slope: [10.0, 5.0, 10.0]     # 1/s
  switching_gain: [4.0, 5.0, 4.0]      # m/s², m/s², rad/s²: seed eq. (36)'s, twice in x and φ
  boundary_layer: [0.1, 0.05, 0.1]     # m/s, m/s, rad/s
  observer_bandwidth: 120.0
  observer_delay: 0.001
  action: residual
  residual_scale: 0.2       # m/s², m/s², rad/s² per unit action
  pretension: 10.0          # N of planning floor per unit of the fourth action entry
  slack_weight: 50.0        # weight of the share of physics steps with a slack cable
  observe_base_command: true
  chatter_weight: 1.0
  action_weight: 0.3        # weight of |residual|² + max(a_p, 0)² in the reward
  smooth_weight: 30.0
  sigma_pos: [0.0002, 0.002]  # the base tracks to under 0.1 mm
  sigma_phi: [0.0005, 0.005]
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
