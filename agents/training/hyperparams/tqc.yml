# TQC (sb3-contrib) on the randomized-delay env, in rl-baselines3-zoo's format.
sbw_gym/SteerByWireRandom-v1: &random
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=2, n_quantiles=25)"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 4000
  train_freq: 1
  gradient_steps: 2
  gamma: 0.98
  tau: 0.01
  top_quantiles_to_drop_per_net: 2
  env_kwargs: {}
  # The agents' decision period (10 control periods) and history features (150 ms), as the zoo applies
  # wrappers; sbw-train reads the same arguments for its batched env. Add `residual: baselines.factories:lqr`
  # (and `residual_scale: 0.2`) for a residual agent.
  env_wrapper:
    - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}

# The same on the randomized plant (domain randomization): only the id differs.
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random
