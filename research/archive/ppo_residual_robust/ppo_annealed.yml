# An experiment on the randomized plant (see README.md here), in the zoo format of agents/training/hyperparams/ppo.yml.
sbw_gym/SteerByWireRandomPlant-v1:
  n_timesteps: !!float 6e6
  policy: 'MlpPolicy'
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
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
  agent_kwargs:
    design: subsampled
    history: 150
    action_repeat: 10
