# RecurrentPPO (sb3-contrib) on the randomized-delay env, in rl-baselines3-zoo's format.
sbw_gym/SteerByWireRandom-v1: &random
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64], vf=[64]), lstm_hidden_size=64, log_std_init=-1.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_kwargs: {}
  # The agents' decision period (10 control periods) and history features (150 ms), as the zoo applies
  # wrappers; sbw-train reads the same arguments for its batched env. Add `residual: baselines.factories:lqr`
  # (and `residual_scale: 0.2`) for a residual agent.
  env_wrapper:
    - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}

# The same on the randomized plant (domain randomization): only the id differs.
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random

# Every randomized condition at once (delay, plant, per-command jitter): delays up to 150 + 30 ms, so the
# features summarize the whole 200-command history; the LSTM can infer the delay from how the angle answers.
# Larger minibatches and fewer epochs: the LSTM's backward pass over padded sequences dominates the time
# on a CPU (about 190 decisions/s with the settings above, against 5000 for PPO).
sbw_gym/SteerByWireRandomAll-v1:
  <<: *random
  batch_size: 4000
  n_epochs: 5
  env_wrapper:
    - sbw_gym.wrappers.wrap: {decision_period: 10, history: 200}
