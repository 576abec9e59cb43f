# A residual over the integral SMC on the realistic plant that may also raise the cables'
# internal pretension (the `pretension` action entry: up to 20 N more on the 5 N planning floor)
# and is penalised for slack time (`slack_weight` 50: the share of physics steps with a slack
# cable) and for the pretension it uses (part of `action_weight`'s |c|²). Otherwise the settings of
# agents/configs/ppo_realistic_taut.yml (slack_weight 20). Train, bounded by steps:
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_taut_slack50.yml --seed 1
algo: ppo
policy: MlpPolicy
total_timesteps: 3000000
n_envs: 16
torch_threads: 1
init_log_std: -2.5          # initial exploration std 0.08
checkpoint_every: 500000
env:
  task: random
  mass: [1.0, 4.0]   # covers evaluation at 1.5-3.5 kg with the +-0.5 kg payload change
  plant: elastic
  randomize: full
  base: smc_integral       # a zero action is smc_integral
  integral_gain: 40.0
  action: residual
  residual_scale: 1.0       # m/s², m/s², rad/s² per unit action
  pretension: 20.0          # N of planning floor per unit of the fourth action entry
  slack_weight: 50.0        # weight of the share of physics steps with a slack cable
  chatter_weight: 3.0
  observe_base_command: true
  action_weight: 0.3          # weight of |residual|² + max(a_p, 0)² in the reward
  smooth_weight: 30.0
  sigma_pos: [0.001, 0.01]
  sigma_phi: [0.002, 0.02]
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
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
