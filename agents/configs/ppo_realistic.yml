# PPO residual-rate policy for the realistic plant: ppo.yml's settings (see there for how they
# were found), trained on elastic cables with every imperfection of randomize="full" drawn per
# episode (sensor noise and delay, motor friction, anchor errors, a step wrench, a payload that
# changes mid-episode, the mass in [1.5, 3.5] kg), for the comparison with smc_integral under
# `agents.evaluate --condition full`. Not tuned separately.
algo: ppo
policy: MlpPolicy
total_timesteps: 20000000   # an upper bound; give train a --max-minutes budget
n_envs: 16
torch_threads: 2
init_log_std: -2.5          # initial exploration std 0.08 of the rate (0.02 m/s² per step)
checkpoint_every: 1000000
env:
  task: random
  mass_range: [1.5, 3.5]
  base: smc
  plant: elastic
  randomize: full
  action: residual_rate     # the action moves the residual; the env integrates it
  residual_rate: 5.0        # full scales per second at |a| = 1 (0.05 per 10 ms step)
  smooth_weight: 0.1        # weight of |a|² (the residual's rate) in the reward
  sigma_pos: [0.0003, 0.003]  # narrow and wide position widths of the reward, m
  sigma_phi: [0.001, 0.01]    # narrow and wide orientation widths, rad
vecnormalize:
  norm_obs: true
  norm_reward: true         # rewards are normalised (by a running std of the return)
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
