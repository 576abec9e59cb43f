# rl-baselines3-zoo (rl-zoo3) hyperparameters for the recommended policy's training,
# agents/configs/ppo_realistic_basecmd_lin.yml (agents/zoo/ppo_integral_basecmd_lin), as far as
# rl-zoo3 expresses them. From the repository root, with the `clients` extra installed:
#   python -m rl_zoo3.train --algo ppo --env cablegym/CableRobot-v0 --gym-packages cablegym \
#       -conf agents/configs/rl_zoo3/ppo.yml --seed 4 --num-threads 1 --save-freq 1000000 \
#       --eval-freq -1 -f logs
#   python -m rl_zoo3.enjoy --algo ppo --env cablegym/CableRobot-v0 --gym-packages cablegym \
#       -f logs --no-render -n 1000
# (--save-freq 1000000 is agents.train's checkpoint_every, --num-threads 1 its torch_threads;
# neither has a place in this file.)
# What rl-zoo3 does differently from agents.train:
# - Its envs are 16 gym.make envs in a DummyVecEnv under a Monitor each, where agents.train
#   steps one cablegym.sb3.CableRobotVecEnv (one Rust batch): the same environment and options,
#   stepped several times slower, and seeded otherwise, so a run does not repeat agents.train's
#   run of the same seed step for step.
# - The actor's zeroed last layer has no hyperparameter: the callback agents.zoo_hooks
#   .ZeroInitActor applies it when training starts (log_std_init below sets agents.train's
#   init_log_std -2.5).
# - VecNormalize's options are the same; rl-zoo3 adds gamma to them itself, as agents.train does.
cablegym/CableRobot-v0:
  policy: MlpPolicy
  n_timesteps: !!float 6e6
  n_envs: 16
  env_kwargs:
    task: random
    mass: [1.0, 4.0]
    plant: elastic
    randomize: full
    base: smc_integral
    integral_gain: 40.0
    action: residual
    residual_scale: 1.0
    chatter_weight: 3.0
    observe_base_command: true
    action_weight: 0.3
    smooth_weight: 30.0
    sigma_pos: [0.001, 0.01]
    sigma_phi: [0.002, 0.02]
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0, 'clip_reward': 10.0}"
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
  policy_kwargs: "dict(log_std_init=-2.5, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
  callback:
    - agents.zoo_hooks.ZeroInitActor
