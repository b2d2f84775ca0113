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
    n_epochs: 4
    n_steps: 32
    policy_kwargs:
      log_std_init: -0.5
      net_arch:
        pi:
        - 64
        - 64
        vf:
        - 64
        - 64
  n_envs: 1024
  n_timesteps: 40000000
  normalize:
    clip_obs: 10.0
    gamma: 0.995
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
