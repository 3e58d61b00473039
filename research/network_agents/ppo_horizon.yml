# ppo-horizon-network: ppo-residual-network's settings (agents/training/hyperparams/ppo.yml, the
# SteerByWireNetwork-v1 entry) on the network id made to take horizon packets of 120 commands and to report the
# packets' timestamps (observe_network). Every 10 ms the agent decides an aligned plan of 4 corrections, 10 ms each
# (sbw_gym.plans.HorizonPlan(120, 4, 10, align=True)), starting where its packets are played: at the actuator's
# reported delay. Each control step sends the packet of the plan from that step on, every entry the base's command of
# the step plus the plan's correction for the period the entry is for; a packet played as late as the last one
# plays the plan's first entry, one played up to 30 periods later (a burst of losses) the entry for that period.
# 120 commands cover the actuator latency (20-100 ms), the bus and a burst of losses. The features add the
# measurement's age and the actuator's delay report (network: true).
sbw_gym/SteerByWireNetwork-v1:
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_kwargs: {horizon: 120, observe_network: true}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2,
         plan_step: 10, plan_length: 4, plan_align: true, network: true}
