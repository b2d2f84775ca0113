# PPO with a squashed, state-dependent exploration (gSDE, Raffin et al. 2022) instead of a
# Gaussian whose samples are clipped to [-1, 1]: `sur-train --algo ppo --hyperparams
# train/hyperparams/ppo-sde.yml`. The v1 block of ppo.yml (its curriculum and settings)
# with use_sde, squash_output (tanh: an action at the bound still has a gradient) and
# gSDE's usual log_std_init of -2 (docs/training.md, Results, v1: exploration).
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}

SUR-Obstacles-v1:
  <<: *common
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}
  curriculum:
    - timesteps: 5000000
      learning_rate: 3.0e-4
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
  n_envs: 256
  n_timesteps: 12000000
  hyperparams:
    n_steps: 128
    batch_size: 4096
    n_epochs: 8
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: 2.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    use_sde: true  # the differences from ppo.yml: gSDE ...
    sde_sample_freq: 4  # ... with a new noise matrix every 4 steps (0.4 s) ...
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -2.0,
                    squash_output: true}  # ... squashed by tanh
