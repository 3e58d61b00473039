# bench_filtered.yml for the longer-slope networks (ppo_past_every.yml): the same settings, the same past: 15 features.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireBenchRandom-v1 --hyperparams research/agents_v3/bench_filtered_past.yml \
#     --init runs/ppo-past-every-sS/supervised --decisions 2000000 --seed S --eval-freq 1000000 --eval-episodes 10 \
#     --checkpoint-freq 500000 --no-progress-bar --name bench-past-filtered-sS --log-dir runs/bench-past-filtered-sS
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
        {decision_period: 10, history: 200, past: 15, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
