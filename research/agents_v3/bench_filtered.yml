# The bench's network trained with its correction filter in the loop: bench_specialist.yml (the network of an
# every-condition seed trained on for the bench's plant and sensor under random references, the bench's own
# references held out) with its decisions low-passed at 50 ms (correction_filter, sbw-train's own key,
# agents/smoothing.py), the time constant research/agents_v3/bench-network-s*.md picked on validation episodes.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireBenchRandom-v1 --hyperparams research/agents_v3/bench_filtered.yml \
#     --init runs/ppo-every-sS/supervised --decisions 2000000 --seed S --name bench-filtered-sS ...
sbw_gym/SteerByWireBenchRandom-v1:
  correction_filter: 0.05
  n_envs: 16
  n_timesteps: !!float 2e6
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
