# ppo-coin-e4-v2.yml (ppo-v6's file) with twice the paper-like layouts: paper_fraction
# 0.3 in the first stage (was 0.15) and 0.5 in the second (was 0.25). Why: on v2 a shortcut
# no longer counts, and ppo-v6 fails the paper scenarios' long legs at 1 m depth (it dives
# and strays 1.5 m from the path where nothing blocks it) while it avoids well on the
# procedural layouts, which are 75-85 % of what it trained on.
# `sur-train --algo ppo --hyperparams train/hyperparams/ppo-coin-e4-v2-paper50.yml`
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}

SUR-Obstacles-v2:
  <<: *common
  curriculum:
    - timesteps: 5000000
      learning_rate: 3.0e-4
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
        paper_fraction: 0.3
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.5
  mirror: true
  tie_break: true
  n_envs: 256
  n_timesteps: 12000000
  hyperparams:
    n_steps: 128
    batch_size: 4096
    n_epochs: 4  # the one difference from ppo-coin.yml
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: 2.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -0.5}
