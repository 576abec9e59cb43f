# agents/configs/ppo_realistic_tuned_chatter.yml's residual, trained from a zeroed actor, with the
# base controller's own command in the observation (observe_base_command) and a penalty on the
# residual's magnitude (action_weight 0.3):
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_basecmd.yml --seed 4 \
#       --total-timesteps 5000000
# Runs, two at a time, 8-15 min each, every checkpoint judged by agents.select on 300 episodes
# per cell from seed 5000 (target (b) against the tuned integral SMC; best checkpoint's cells and
# its worst ratio to the bounds), from a zeroed actor unless said:
#   observe_base_command, no chatter_weight, 15 min, seed 2          3 of 6
#   observe_base_command, chatter_weight 3, 15 min, seed 2           3 of 6
#   and action_weight 0.1, 12 min, seed 2                            5 of 6 (1.0205)
#   action_weight 0.3 (this file), 12 min, seed 2                    5 of 6 (1.0044)
#   action_weight 0.5, 12 min, seed 2                                3 of 6
#   action_weight 1.0, 12 min, seed 2                                4 of 6
#   action_weight 3.0, 12 min, seed 2                                3 of 6
#   action_weight 0.3 (this file), 12 min, seed 3                    3 of 6 (its checkpoints at
#       2-5M steps win random references at 2.5 kg and lose both circle cells at 2.5 and
#       3.5 kg instead)
#   action_weight 0.3 (this file), 12 min, seed 4                    5 of 6 (1.0000: it misses
#       random references at 3.5 kg by less than 0.005 % more chattering): the 5.0M-step checkpoint,
#       the superseded ppo_integral_basecmd
#   action_weight 0.5, fine-tuning seed 2's 5.0M-step checkpoint (--init-from), 8 min, seed 4
#                                                                    4 of 6
# On the 1000 test episodes per cell from seed 2000, seed 4's chosen checkpoint meets 6 of 6 and
# seed 2's 5 of 6 (it misses random references at 2.5 kg by 0.2 +- 0.23 % more error).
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
  chatter_weight: 3.0
  observe_base_command: true   # the base law's own command, 3 more observation entries
  action_weight: 0.3          # weight of |residual|² in the reward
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
