# ppo-coin-e4-v2-paper50.yml (ppo-v7's file) with table3 weighted three times in the
# paper-like layouts (`paper_weights`: table3 3, the other five 1, so 3 of 8 paper-like
# layouts start from table3 instead of 1 of 6). Why: ppo-v7 fails table3 about half the
# time: with the post dead ahead and the wall out of its beam, it takes the side its coin
# gives and, on the wall's side, does not turn back when the wall shows up. More episodes
# of that kind may teach it to turn back. The table3-variants suite is never drawn: these
# are perturbed and mirrored table3 layouts (train.distribution.paper_like).
# `sur-train --algo ppo --hyperparams train/hyperparams/ppo-coin-e4-v2-paper50-table3.yml`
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
        paper_weights: {table3: 3.0, case1_tracking: 1.0, case2_static: 1.0, case3_moving: 1.0,
                        pool_tracking: 1.0, pool_obstacles: 1.0}
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.5
        paper_weights: {table3: 3.0, case1_tracking: 1.0, case2_static: 1.0, case3_moving: 1.0,
                        pool_tracking: 1.0, pool_obstacles: 1.0}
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
