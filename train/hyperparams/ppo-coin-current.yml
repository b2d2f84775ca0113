# ppo-coin-e4.yml (ppo-v5's recipe) with half the paper-like layouts in a random mean
# current of up to 0.1 m/s, the one difference (`paper_current_mps: 0.1`):
# `sur-train --algo ppo --hyperparams train/hyperparams/ppo-coin-current.yml`. Why: ppo-v5
# met currents only on the procedural levels and collides in most held-out paper
# scenarios in a 5-10 cm/s current (docs/baselines.md; docs/training.md, twelfth session).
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
        paper_current_mps: 0.1  # the one difference
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.25
        paper_current_mps: 0.1
  mirror: true
  tie_break: true
  n_envs: 256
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
