# Longer slopes (sbw_gym.features, past: 15): the first stage of ppo-residual-every's lineage, ppo-residual-all's
# recipe (research/every_condition/ppo_all_wide.yml: 8M decisions on SteerByWireRandomAll-v1, the rate annealed
# from 3e-4), with the reference's and the measured angle's mean slopes over the last 2-16 decisions (20-160 ms)
# added to the features: what a network needs to see a sine's curvature, and how the angle answered its commands
# (the plant, as a history-based adaptation reads it). Everything else as shipped. From scratch: the features grow.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/ppo_past_all.yml \
#     --seed S --eval-freq 500000 --eval-episodes 20 --checkpoint-freq 500000 --no-progress-bar \
#     --name ppo-past-all-sS --log-dir runs/ppo-past-all-sS
sbw_gym/SteerByWireRandomAll-v1:
  n_timesteps: !!float 8e6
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
  env_kwargs: {}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, past: 15, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
