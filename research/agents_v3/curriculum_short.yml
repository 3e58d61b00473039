# A curriculum over the delay, stage 1 of 2: the quarter-cost PPO recipe (agents/training/hyperparams/ppo.yml's
# SteerByWireRandomAll-v1 entry) on the short delays first. 0.5M decisions of SteerByWireRandomAll-v1 with the
# base delay drawn in 20-60 ms (the id's plant randomization and 30 ms jitter kept), at the constant rate 3e-4;
# stage 2 (curriculum_full.yml) trains on from its network over the whole 20-150 ms for 1.5M more: 2M in all,
# a quarter of ppo-residual-all's 8M.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/curriculum_short.yml \
#     --seed S --checkpoint-freq 250000 --name curriculum-short-sS --log-dir runs/curriculum-short-sS ...
sbw_gym/SteerByWireRandomAll-v1:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_kwargs: {delay: [0.02, 0.06]}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
