# An experiment on every randomized condition at once (see README.md here), in the zoo format of
# agents/training/hyperparams/ppo.yml: the shipped ppo-residual-all settings (a residual on lqr-gentle
# scheduled on the online delay estimate, 8M decisions, the learning rate annealed to 0) with 64 sub-envs
# instead of 16, each still rolling out one whole 5 s episode (500 decisions) per update, in minibatches of
# 1600 instead of 400 (still 20 per epoch, 10 epochs): each update fits 64 episodes' delays, plants and jitter
# instead of 16, with a quarter of the updates, against the spread of the shipped settings' seeds.
sbw_gym/SteerByWireRandomAll-v1:
  n_timesteps: !!float 8e6
  policy: 'MlpPolicy'
  n_envs: 64
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  n_steps: 500
  batch_size: 1600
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
