# SAC on the randomized-delay env, in rl-baselines3-zoo's format.
# `agent_kwargs` is this project's one addition (the zoo has no such key):
# the observation design, the action repeat and the residual mode of agents.train.
sbw_gym/SteerByWireRandom-v1: &random
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  policy_kwargs: "dict(net_arch=[64, 64])"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 4000
  train_freq: 1
  gradient_steps: 2
  gamma: 0.98
  tau: 0.01
  ent_coef: 'auto'
  env_kwargs: {}
  agent_kwargs:
    design: subsampled
    history: 150
    action_repeat: 10

# The same on the randomized plant (domain randomization): only the id differs.
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random
