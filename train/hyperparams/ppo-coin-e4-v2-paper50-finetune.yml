# ppo-coin-e4-v2-paper50.yml (ppo-v7's file) with a third stage: from 12M steps, 3M more
# at a low learning rate (5e-5 falling to 1e-5) on more paper-like layouts (paper_fraction
# 0.6, was 0.5), half of them in a mean current of up to 0.12 m/s. Meant to continue a
# 12M-step run of ppo-v7's file: `sur-train --algo ppo --hyperparams
# train/hyperparams/ppo-coin-e4-v2-paper50-finetune.yml --seeds K --out RUN --resume
# --trust-model` on a copy of that run's folder. Why: past 12M steps at 2e-4 the policy
# swings from checkpoint to checkpoint (docs/training.md, seventeenth session).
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
    - timesteps: 7000000
      learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.5
    - learning_rate: 5.0e-5
      final_learning_rate: 1.0e-5
      distribution:
        levels: {medium: 0.5, hard: 0.5}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.6
        paper_current_mps: 0.12
  mirror: true
  tie_break: true
  n_envs: 256
  n_timesteps: 15000000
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
