# Longer slopes, second stage, with 150 ms inside the training range: ppo_past_every.yml (2M decisions on the
# every-condition mixture from the first stage's network, ppo_past_all.yml) with two changes. The mixture's
# SteerByWireRandomAll-v1 draws its base delay in 20-165 ms, not 20-150 (with its +-30 ms jitter, at most 195 ms,
# inside the 200 ms history), and the residual's base is the widened lqr_gentle_delay_estimate_wide that the shipped
# agent acts with, not the one it trained on. Why: on the delay sweep the longer slopes' seeds lose only at 150 ms,
# the top of their training range: 1.00-1.10 times lqr-delay-estimate there, 0.73-0.93 at 30-120 ms
# (research/agents_v3/past/sweep-delays.md).
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/ppo_past_wide.yml \
#     --init runs/ppo-past-all-sS/model --seed S --eval-freq 500000 --eval-episodes 20 --checkpoint-freq 250000 \
#     --no-progress-bar --name ppo-past-wide-sS --log-dir runs/ppo-past-wide-sS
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
    - {env: sbw_gym/SteerByWireRandomAll-v1, n_envs: 6, env_kwargs: {delay: [0.02, 0.165]}}
    - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireNetwork-v1, n_envs: 4}
    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 2, env_kwargs: {delay: [0.12, 0.165], friction: coulomb}}
  env_wrapper:
    - sbw_gym.wrappers.wrap:
        {decision_period: 10, history: 200, past: 15, residual: baselines.factories:lqr_gentle_delay_estimate_wide, residual_scale: 0.2}
