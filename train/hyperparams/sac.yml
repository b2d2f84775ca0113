# SAC hyperparameters, RL-Zoo style: keyed by env id; anchors share blocks.
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, gamma: 0.99}
  distribution:
    levels: {easy: 0.3, medium: 0.5, hard: 0.2}
    pool_size: 300
    tight_fraction: 0.5

SUR-Obstacles-v0:
  <<: *common
  n_envs: 8
  n_timesteps: 300000
  hyperparams:
    buffer_size: 300000
    learning_starts: 5000
    batch_size: 256
    learning_rate: 3.0e-4
    gamma: 0.99
    tau: 0.005
    train_freq: 8
    gradient_steps: 8
    ent_coef: auto
    policy_kwargs: {net_arch: [128, 128]}
