# agents/configs/ppo_realistic_basecmd.yml with the learning rate decayed linearly from 3e-4 to 0
# over its 6 M agent steps, which a run trains in 7-7.5 minutes beside another on a 2-core
# machine (agents/zoo/ppo_integral_basecmd_lin/command.txt):
#   python -m agents.train --algo ppo --config agents/configs/ppo_realistic_basecmd_lin.yml \
#       --seed 4 --out runs/ppo_integral_basecmd_lin --no-progress-bar
# With a constant rate, the checkpoints of one run move between 4 and 5 of 6 cells from one
# million steps to the next (ppo_realistic_basecmd.yml); a decaying rate is meant to let the
# late checkpoints settle (OpenAI Baselines' PPO2 MuJoCo defaults decay 3e-4 linearly to 0 too).
# Runs, two at a time, every checkpoint judged by agents.select on 300 episodes per cell from
# seed 5000 (target (b) against the tuned integral SMC; best checkpoint's cells and its worst
# ratio to the bounds), 6.0 M steps each (7-7.5 min):
#   seed 2    3 of 6 (1.0222; every checkpoint misses circle 2.5 and 3.5 kg and random 2.5 kg)
#   seed 3    6 of 6 (0.9996: its 5.0 M-step checkpoint and final model)
#   seed 4    6 of 6 (0.9970: its 4.0 and 5.0 M-step checkpoints and final model): the final
#             model, agents/zoo/ppo_integral_basecmd_lin
#   seed 5    5 of 6 (1.0093: its 1.0 M-step checkpoint; later ones 3-4 of 6)
#   seed 6    4 of 6 (1.0249: its 2.0 M-step checkpoint; later ones 3-4)
#   seed 7    5 of 6 (1.0334: its 1.0 M-step checkpoint; later ones 2-4)
# So the decay settles some runs (seeds 3 and 4) and not others.
# On the 1000 test episodes per cell from seed 2000, seed 4's final model meets 6 of 6 (slack
# counted as tau < 0; docs/results_superseded.md, "How slack is counted").
algo: ppo
policy: MlpPolicy
total_timesteps: 6000000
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
  learning_rate: lin_3e-4   # linear decay to 0 at total_timesteps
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
