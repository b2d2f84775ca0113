# SAC on SUR-Obstacles-v2 with ppo-v7's layouts (ppo-coin-e4-v2-paper50.yml's curriculum,
# its first stage shortened to SAC's step counts). Why these settings: on one CPU core
# SB3's gradient step bounds SAC (about 190 per second for [128, 128] and minibatch 128,
# docs/training.md, Throughput), so an update-to-data ratio of 1 makes 190 env steps/s;
# a ratio of 0.25 (64 robots step, then 16 gradient steps) made 650-700 (minibatch 256).
# A control period of 0.3 s (action_repeat 3): one 0.1 s command barely changes the
# hull's motion, and SAC's critic was flat in surge (docs/training.md, Pipeline).
# `sur-train --algo sac --hyperparams train/hyperparams/sac-v2-paper50.yml`
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}

SUR-Obstacles-v2:
  <<: *common
  curriculum:
    - timesteps: 1000000
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
        paper_fraction: 0.3
    - distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.5
  action_repeat: 3
  n_envs: 64
  n_timesteps: 3000000
  hyperparams:
    buffer_size: 1000000
    learning_starts: 20000
    batch_size: 256
    learning_rate: 3.0e-4
    gamma: 0.995
    tau: 0.005
    train_freq: 1
    gradient_steps: 16
    ent_coef: auto_0.1
    policy_kwargs: {net_arch: [128, 128]}
