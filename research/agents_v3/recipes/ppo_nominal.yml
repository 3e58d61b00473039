# ppo_every.yml with the mixture's rows moved toward the paper's plant: 3 of SteerByWireRandom-v1 (the paper's plant,
# 20-150 ms), 3 of SteerByWireJitter-v1 (90 +- 30 ms), 3 of SteerByWireRandomAll-v1 (the randomized plant), 2 of
# the bench-random id, 3 of the network, 2 long delays with the paper's friction: 11 of 16 rows on the paper's plant
# (ppo_every.yml: 6), where five of the seven leaderboard groups are. Everything else as ppo_every.yml.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/recipes/ppo_nominal.yml \
#     --init agents/models/ppo-residual-all --seed S --eval-freq 500000 --eval-episodes 20 --checkpoint-freq 250000 \
#     --no-progress-bar --name ppo-nominal-sS --log-dir runs/ppo-nominal-sS
sbw_gym/SteerByWireRandomAll-v1:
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
  env_mixture:
    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 3}
    - {env: sbw_gym/SteerByWireJitter-v1, n_envs: 3}
    - {env: sbw_gym/SteerByWireRandomAll-v1, n_envs: 3}
    - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 2}
    - {env: sbw_gym/SteerByWireNetwork-v1, n_envs: 3}
    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 2, env_kwargs: {delay: [0.12, 0.165], friction: coulomb}}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
