# SAC residual over the boundary-layer SMC, trained on random references with the true mass
# drawn from [1.5, 3.5] kg each episode (the controller assumes 2.5 kg).
#
# How these were found: not tuned on this task. They are SB3's SAC defaults (as in rl-zoo3's
# continuous-control settings) with a smaller update-to-data ratio for 2 CPU cores
# (8 envs, 2 gradient steps per vector step) and learning_starts 0, so that the first actions
# are the zero-initialised actor's (the SMC's), not uniform noise. Only PPO was tuned (ppo.yml).
algo: sac
policy: MlpPolicy
total_timesteps: 1000000
n_envs: 8
torch_threads: 2
init_log_std: -2.0          # the actor's log-std layer starts at this constant
checkpoint_every: 250000
env:
  task: random
  mass: [1.5, 3.5]
  base: smc
  action: residual
vecnormalize:
  norm_obs: true
  norm_reward: false        # rewards are not normalised (the replay buffer keeps raw ones)
  clip_obs: 10.0
hyperparameters:
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 0
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs:
    net_arch: {pi: [256, 256], qf: [256, 256]}
    activation_fn: relu
