# RecurrentPPO (sb3-contrib; `ppo_lstm` in policies/algos.py): the shipped PPO's config
# (ppo-coin-e4.yml: curriculum, normalisation, rollout, optimiser, network) with an LSTM
# in front of the actor's MLP instead of a memoryless network, for issue 13's memory
# comparison: `sur-train --algo ppo_lstm` (this file is its default). Not mirror-
# equivariant (mirror and tie_break need the feed-forward PPO policy: refused here).
# The critic has no LSTM of its own (enable_critic_lstm: false: a linear layer in its
# place), which keeps the rollout and the update cheaper; 64 hidden units.
# RecurrentPPO's minibatches are whole stretches of each robot's rollout, cut at its
# episode starts (the LSTM is trained through at most n_steps = 128 steps, 12.8 s, back in
# time); any batch_size works (sequences are padded), 4096 = 32 robots' 128-step rollouts.
common: &common
  policy: MlpLstmPolicy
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
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
        paper_fraction: 0.25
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
    policy_kwargs:
      net_arch: {pi: [128, 128], vf: [128, 128]}
      log_std_init: -0.5
      lstm_hidden_size: 64
      enable_critic_lstm: false
