# PPO on the randomized-delay env, in rl-baselines3-zoo's format.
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
  # The agents' decision period (10 control periods) and history features (150 ms), as the zoo applies
  # wrappers; sbw-train reads the same arguments for its batched env. Add `residual: baselines.factories:lqr`
  # (and `residual_scale: 0.2`) for a residual agent.
  env_wrapper:
    - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}

# The randomized plant (domain randomization): the same settings, only the id differs.
# Tried against them on held-out episodes (research/archive/ppo_residual_robust/): gamma 0.99, an annealed
# learning rate (lin_3e-4, 6M decisions), the error-integral (annealed and constant rate), fine-error
# and errors designs, an action-rate penalty, a correction bound of 0.1 or 0.4, 128x128 networks, training
# delays of 5-165 ms, less exploration noise (log_std_init -2 or -3, from scratch or refining trained
# seeds with --init, or a schedule from -1 to -3 within one run), gSDE exploration; none did better. A residual on the LQR (--base lqr) did, in
# the mean over three seeds (ppo-residual-lqr).
sbw_gym/SteerByWireRandomPlant-v1:
  <<: *random

# Every randomized condition at once (delay, plant, per-command jitter): delays up to 150 + 30 ms, so the
# features summarize the whole 200-command history. ppo-residual-all's settings: a residual on lqr-gentle
# scheduled on the online delay estimate, policy and value networks of 128 x 128, 8M decisions with the
# learning rate annealed to 0 (as research/every_condition/ppo_all_wide.yml, which trained it), its network then
# picked among the run's checkpoints by python -m agents.training.selection. Tried against them on held-out
# episodes (research/every_condition/): lqr-gentle alone or the tuned LQR as the base, the base run 20 ms past the
# estimate, 4M decisions at a constant rate, 64 x 64 networks (the previous ppo-residual-all), log_std_init -2
# with those; none did better.
sbw_gym/SteerByWireRandomAll-v1:
  <<: *random
  n_timesteps: !!float 8e6
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  learning_rate: lin_3e-4
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}

# The network (docs/network.md): both links on a loaded CAN bus, burst losses, actuator latency 20-100 ms and
# sensor latency 5-20 ms drawn per episode. ppo-residual-network's settings: ppo-residual-all's (a residual on
# lqr-gentle scheduled on the online delay estimate, 128 x 128 networks, the learning rate annealed to 0) on the
# network id, for the 3M decisions the machine could give it (agents/README.md). The agent that sends horizon
# packets on the same id (ppo-horizon-network: horizon=120, observe_network, an aligned plan) has its own file,
# research/network_agents/ppo_horizon.yml, as a YAML holds one entry per id.
sbw_gym/SteerByWireNetwork-v1:
  <<: *random
  n_timesteps: !!float 3e6
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  learning_rate: lin_3e-4
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
