# ppo-residual-every: ppo-residual-all's network (agents/models/ppo-residual-all, 7.75M decisions on
# SteerByWireRandomAll-v1) trained on for 2M more decisions on a mixture of every condition the leaderboard
# has, with its references and seeds held out: the randomized plant, delay and jitter (SteerByWireRandomAll-v1),
# the bench's plant and sensor under random references (SteerByWireBenchRandom-v1), the network
# (SteerByWireNetwork-v1) and long delays up to 165 ms under the paper's friction (where ppo-residual-all holds a
# limit cycle: 12.1 mrad on the paper's ramp at 150 ms, 1.6 at 120 ms). The same base, features and networks; the
# learning rate annealed from 1e-4 (a third of the first run's start) to 0. sbw-train's own key env_mixture
# (agents/training/mixture.py): the zoo cannot train this entry.
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/ppo_every.yml \
#     --init agents/models/ppo-residual-all --seed S --name ppo-every-sS --log-dir runs/ppo-every-sS ...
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
    - {env: sbw_gym/SteerByWireRandomAll-v1, n_envs: 6}
    - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireNetwork-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 2, env_kwargs: {delay: [0.12, 0.165], friction: coulomb}}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, residual: baselines.factories:lqr_gentle_delay_estimate, residual_scale: 0.2}
