# An experiment on every randomized condition at once (see README.md here), in the zoo format of
# agents/training/hyperparams/ppo.yml: the shipped ppo-residual-all settings (a residual on lqr-gentle
# scheduled on the online delay estimate, 8M decisions, the learning rate annealed to 0) with less
# exploration noise at the start, log_std_init -2 instead of -1, which on the randomized plant made the
# seeds agree (research/archive/ppo_residual_robust/ppo-residual-robust-std.md), against the spread of the shipped settings' seeds under jitter.
sbw_gym/SteerByWireRandomAll-v1:
  n_timesteps: !!float 8e6
  policy: 'MlpPolicy'
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_kwargs: {}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
