"""Helpers shared by the agents tests."""

from __future__ import annotations


def write_yaml(tmp_path, log_std_init, history=150):
    """A tiny PPO YAML (zoo format) for the random-delay env: seconds of training, 0.2 s episodes."""
    path = tmp_path / f"ppo-{log_std_init}-{history}.yml"
    path.write_text(
        "sbw_gym/SteerByWireRandom-v1:\n"
        "  n_timesteps: 256\n"
        "  policy: MlpPolicy\n"
        "  n_envs: 4\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': True}\"\n"
        f'  policy_kwargs: "dict(net_arch=[16], log_std_init={log_std_init})"\n'
        "  env_kwargs: {episode_duration: 0.2}\n"
        f"  env_wrapper: [{{sbw_gym.wrappers.wrap: {{decision_period: 10, history: {history}}}}}]\n"
        "  n_steps: 32\n  batch_size: 64\n  n_epochs: 2\n"
    )
    return path


def closed_loop(policy, env, steps: int = 300):
    """The commands ``policy`` sends the single env ``env`` in closed loop over ``steps`` control steps from seed 3."""
    import numpy as np

    obs, _ = env.reset(seed=3)
    policy.reset()
    out = []
    for _ in range(steps):
        action = policy.predict(obs[None])[0].reshape(env.action_space.shape)
        obs, *_ = env.step(action)
        out.append(action.copy())
    return np.array(out)
