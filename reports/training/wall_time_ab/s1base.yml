SUR-Obstacles-v1:
  distribution:
    clear_fraction: 0.1
    levels:
      easy: 0.7
      medium: 0.3
    pool_size: 300
    tight_fraction: 0.3
  hyperparams:
    batch_size: 4096
    clip_range: 0.2
    ent_coef: 0.0
    gae_lambda: 0.95
    gamma: 0.995
    learning_rate: 0.0003
    max_grad_norm: 0.5
    n_epochs: 8
    n_steps: 128
    policy_kwargs:
      log_std_init: -0.5
      net_arch:
        pi:
        - 128
        - 128
        vf:
        - 128
        - 128
  n_envs: 256
  n_timesteps: 15000000
  normalize:
    clip_obs: 10.0
    gamma: 0.995
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
