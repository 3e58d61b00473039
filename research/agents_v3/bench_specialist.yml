# A diagnosis, not a shipped agent: can the every-condition network beat the LQR on the bench at all when it
# trains on the bench alone? ppo-residual-every's network (agents/models/ppo-residual-every) trained on for 1M
# decisions on the bench's plant and sensor under random references (SteerByWireBenchRandom-v1, 16 rows), the
# bench's own references held out; ppo_every.yml's settings otherwise, on the base it trained on.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireBenchRandom-v1 --hyperparams research/agents_v3/bench_specialist.yml \
#     --init agents/models/ppo-residual-every --seed 0 --name bench-s0 --log-dir runs/bench-s0 ...
sbw_gym/SteerByWireBenchRandom-v1:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: lin_1e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
