# agents/configs/ppo_realistic_tuned.yml with the chattering penalty chatter_weight 3, for
# fine-tuning a run of agents/configs/ppo_realistic_tuned.yml (agents.train --init-from; the two
# commands of agents/zoo/ppo_integral_tuned_chatter/command.txt):
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_tuned_chatter.yml \
#       --seed 3 --init-from runs/ppo_integral_tuned --trust-pickle --total-timesteps 2002944
# Runs, 10 min each side by side (seed 3), every checkpoint judged by agents.select on 300
# episodes per cell from seed 5000 (target (b) against the tuned integral SMC):
#   chatter_weight 3 (this file)  best 5 of 6 cells (the 2.0M-step checkpoint, 2.5 min in;
#                                 1-4 of 6 for the later ones): agents/zoo/ppo_integral_tuned_chatter
#   chatter_weight 10             best 3 of 6 cells
# On the 1000 test episodes per cell from seed 2000 the chosen checkpoint meets 4 of 6.
# Fine-tuning agents/zoo/ppo_integral_tuned_chatter itself (--init-from) with one value
# of this file changed, two runs at a time, judged the same way (best checkpoint's cells):
#   learning_rate 1.0e-4, 12 min, seed 4                       3 of 6
#   learning_rate 1.0e-4 and chatter_weight 5, 12 min, seed 4  3 of 6
#   tension_weight 0.1, 10 min, seed 5                         4 of 6
#   sigma_pos [0.0003, 0.003], 10 min, seed 6                  4 of 6 (worse after 3 M steps)
#   sigma_pos [0.0005, 0.005], 10 min, seed 6                  4 of 6
# and ppo_realistic_tuned.yml with chatter_weight 3 and tension_weight 0.1 from a zeroed actor
# (10 min, seed 2): 3 of 6. Every checkpoint of every one misses random references at 2.5 kg on
# error; none beats the 5 of 6 of the shipped checkpoint.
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
