# ppo_every.yml with a longer horizon: gamma 0.995 (a 2 s horizon at 10 ms decisions) instead of 0.98 (0.5 s), for
# the slow part of the error: the stick-slip friction's creep after a step and the holds at long delays.
# Everything else as ppo_every.yml.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/recipes/ppo_gamma.yml \
#     --init agents/models/ppo-residual-all --seed S --eval-freq 500000 --eval-episodes 20 --checkpoint-freq 250000 \
#     --no-progress-bar --name ppo-gamma-sS --log-dir runs/ppo-gamma-sS
sbw_gym/SteerByWireRandomAll-v1:
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  n_steps: 500
  batch_size: 400
  n_epochs: 10
  learning_rate: lin_1e-4
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  env_mixture:
    - {env: sbw_gym/SteerByWireRandomAll-v1, n_envs: 6}
    - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireNetwork-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 2, env_kwargs: {delay: [0.12, 0.165], friction: coulomb}}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
