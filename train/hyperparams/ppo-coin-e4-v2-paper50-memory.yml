# ppo-coin-e4-v2-paper50.yml (ppo-v7's file) plus the obstacle memory: `echo_memory: 8`,
# the 8 nearest points of the sonar point map (policies/memory.py) as inputs of the
# mirror-equivariant network (policies/mirror.py reflects them: each point's y). Why:
# ppo-v7 fails table3 about half the time; with one forward beam and no memory it cannot
# know on which side the pool wall is once the post is dead ahead, so it takes its
# avoidance side by the coin and turns into the near wall half the time. With the point
# map it can remember the wall it has seen. Everything else is ppo-coin-e4-v2-paper50.yml's.
# `sur-train --algo ppo --hyperparams train/hyperparams/ppo-coin-e4-v2-paper50-memory.yml`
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
  echo_memory: 8  # the one difference from ppo-coin-e4-v2-paper50.yml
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
