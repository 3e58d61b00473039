# Experiment: the shipped PPO settings trained on delays of 5-165 ms (see README.md here): the
# longest test delays (150 ms) inside the training range, not at its edge, with the same
# nominal delay (85 ms, the middle of the range) for the base controller, and a command
# history that covers the longest delay.
# PPO on the randomized-delay env, in rl-baselines3-zoo's format (see sac.yml for agent_kwargs).
sbw_gym/SteerByWireRandom-v1: &random
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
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
  agent_kwargs:
    design: subsampled
    history: 150
    action_repeat: 10

# The randomized plant (domain randomization): the same settings, only the id differs.
# Tried against them on held-out episodes (research/archive/ppo_residual_robust/): gamma 0.99, an annealed
# learning rate (lin_3e-4, 6M decisions), the error-integral, fine-error and errors designs,
# an action-rate penalty, a correction bound of 0.1; none did better. A residual on the LQR
# (--base lqr) did, in the mean over three seeds (ppo-residual-lqr).
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random
  env_kwargs: {delay: [0.005, 0.165]}
  agent_kwargs:
    design: subsampled
    history: 170
    action_repeat: 10
