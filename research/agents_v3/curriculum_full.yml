# A curriculum over the delay, stage 2 of 2: stage 1's network (curriculum_short.yml, 0.5M decisions at 20-60 ms)
# trained on for 1.5M decisions over the id's whole delay range (SteerByWireRandomAll-v1: 20-150 ms, plant
# randomization, 30 ms jitter), the rate annealed from 3e-4 to 0: 2M decisions in all, a quarter of
# ppo-residual-all's 8M, scored against the same mark as the quarter-cost recipes (README.md).
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/curriculum_full.yml \
#     --init runs/curriculum-short-sS/model --seed S --checkpoint-freq 250000 --name curriculum-sS \
#     --log-dir runs/curriculum-sS ...
sbw_gym/SteerByWireRandomAll-v1:
  n_envs: 16
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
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
  env_kwargs: {}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
