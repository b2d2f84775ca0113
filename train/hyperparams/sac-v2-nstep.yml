# sac-v2-paper50.yml with 10-step returns (SB3's `n_steps`, a replay buffer of n-step
# transitions): a one-step TD target carries the reward of reaching the target back one
# 0.3 s control step per update; ten steps carry it ten times as far.
# `sur-train --algo sac --hyperparams train/hyperparams/sac-v2-nstep.yml`
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}

SUR-Obstacles-v2:
  <<: *common
  curriculum:
    - timesteps: 1000000
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
        paper_fraction: 0.3
    - distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.5
  action_repeat: 3
  n_envs: 64
  n_timesteps: 3000000
  hyperparams:
    buffer_size: 1000000
    learning_starts: 20000
    batch_size: 256
    learning_rate: 3.0e-4
    gamma: 0.995
    tau: 0.005
    train_freq: 1
    gradient_steps: 16
    ent_coef: auto_0.1
    n_steps: 10  # n-step returns (SB3 >= 2.7): 3 s of rewards per TD target
    policy_kwargs: {net_arch: [128, 128]}
