# ppo-coin-e4.yml (ppo-v5's config) with the path error weighed five times as much in
# training (`env_kwargs: {reward_weights: {path_error: 10.0}}`, the one difference):
# `sur-train --algo ppo --hyperparams train/hyperparams/ppo-coin-path.yml`. Why: under
# v1's default weight (2 per time limit at 0.5 m or more off the path) ppo-v5 paid 0.9 for
# wandering 3.4 m off case1_tracking's obstacle-free path, a trade it had no reason to
# refuse; the env's own reward (and so every report) is unchanged.
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}

SUR-Obstacles-v1:
  <<: *common
  curriculum:
    - timesteps: 5000000
      learning_rate: 3.0e-4
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
        paper_fraction: 0.15
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.25
  mirror: true
  tie_break: true
  n_envs: 256
  env_kwargs: {reward_weights: {path_error: 10.0}}  # the one difference
  n_timesteps: 12000000
  hyperparams:
    n_steps: 128
    batch_size: 4096
    n_epochs: 4
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: 2.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -0.5}
