# SAC hyperparameters, RL-Zoo style: keyed by env id; anchors share blocks.
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0, gamma: 0.99}

SUR-Obstacles-v0:
  <<: *common
  distribution:
    levels: {easy: 0.3, medium: 0.5, hard: 0.2}
    pool_size: 300
    tight_fraction: 0.5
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

# v1: an update-to-data ratio of 1 (32 robots step, then 32 gradient steps), a 1M-sample
# replay buffer, rewards scaled by VecNormalize (running return variance, gamma 0.997);
# SAC's actions are tanh-squashed. On one CPU core SB3's gradient step is the bound: 72
# steps/s with [256, 256] and minibatch 256, 191 with [128, 128] and 128 (tenth session,
# docs/training.md, Throughput), so the smaller pair. The curriculum of ppo-paper.yml,
# paper-like layouts included, its first stage shortened to SAC's step counts.
SUR-Obstacles-v1:
  <<: *common
  curriculum:
    - timesteps: 500000
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
        paper_fraction: 0.15
    - distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.25
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.997}
  n_envs: 32
  n_timesteps: 1500000
  hyperparams:
    buffer_size: 1000000
    learning_starts: 10000
    batch_size: 128
    learning_rate: 3.0e-4
    gamma: 0.997
    tau: 0.005
    train_freq: 1
    gradient_steps: 32
    ent_coef: auto
    policy_kwargs: {net_arch: [128, 128]}
