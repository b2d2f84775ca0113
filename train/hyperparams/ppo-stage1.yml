# Stage 1 of the v1 PPO agent (train/hyperparams/ppo.yml, SUR-Obstacles-v1, is stage 2):
# mostly easy layouts, a tenth without obstacles, so that reaching the target is found
# before the harder layouts. `sur-train --algo ppo --hyperparams
# train/hyperparams/ppo-stage1.yml`.
common: &common
  policy: MlpPolicy
  distribution:
    levels: {easy: 0.7, medium: 0.3}
    pool_size: 300
    tight_fraction: 0.3
    clear_fraction: 0.1

SUR-Obstacles-v1:
  <<: *common
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}
  n_envs: 256
  n_timesteps: 30000000
  hyperparams:
    n_steps: 128
    batch_size: 4096
    n_epochs: 8
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: 3.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -0.5}
