# More draws per update: ppo_past_all.yml (the longer slopes' first stage) with 32 sub-envs of 250 decisions each
# per rollout instead of 16 of 500. An episode is 5 s, 500 decisions, and the plant, the delay and the reference are
# drawn per episode, so each of ppo_past_all.yml's updates follows 16 draws; here each follows 32, with the same
# 8000 decisions per update, the same 20 minibatches of 400, the same 10 epochs and the same 1000 updates over 8M
# decisions (the returns are bootstrapped from the critic at the cut, as at every rollout's end). The question: does
# the seeds' spread on the randomized plant shrink when each update averages over twice the plants?
#
#   sbw-train --algo ppo --env sbw_gym/SteerByWireRandomAll-v1 --hyperparams research/agents_v3/ppo_past_draws.yml \
#     --seed S --eval-freq 500000 --eval-episodes 20 --checkpoint-freq 500000 --no-progress-bar \
#     --name ppo-draws-all-sS --log-dir runs/ppo-draws-all-sS
sbw_gym/SteerByWireRandomAll-v1:
  n_timesteps: !!float 8e6
  policy: 'MlpPolicy'
  n_envs: 32
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
  n_steps: 250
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
