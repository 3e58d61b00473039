# CrossQ (sb3-contrib; Bhatt et al., ICLR 2024: batch normalization in the critics instead of target networks,
# for sample efficiency) on the randomized-delay env, in rl-baselines3-zoo's format. The critics are 256 x 256
# rather than the paper's 1024 x 1024, which a 2-core CPU cannot train at the decision rate of the envs.
sbw_gym/SteerByWireRandom-v1: &random
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], qf=[256, 256]))"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 4000
  train_freq: 1
  gradient_steps: 1
  policy_delay: 3
  gamma: 0.98
  ent_coef: 'auto'
  env_kwargs: {}
  # The agents' decision period (10 control periods) and history features (150 ms), as the zoo applies
  # wrappers; sbw-train reads the same arguments for its batched env. Add `residual: baselines.factories:lqr`
  # (and `residual_scale: 0.2`) for a residual agent.
  env_wrapper:
    - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}

# The same on the randomized plant (domain randomization): only the id differs.
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random

# Every randomized condition at once, as ppo-residual-all (a residual on lqr-gentle scheduled on the online delay
# estimate, history 200), with 16 sub-envs: each gradient step follows 16 decisions. Issue 31's quarter-cost try:
# 2M decisions, a quarter of ppo-residual-all's 7.75M.
sbw_gym/SteerByWireRandomAll-v1:
  <<: *random
  n_timesteps: !!float 2e6
  n_envs: 16
  buffer_size: 1000000
  learning_starts: 16000
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
