"""Training throughput: the environment's share of SB3 training time, and SB3 fps per env backend.

Prints, for PPO and SAC with the shipped settings (``agents/training/hyperparams``,
action repeat 10, the subsampled observation design), plain and residual, the
fraction of the training wall time spent stepping the environment (the
project's vector env behind :class:`agents.training.vec_env.SB3VecEnv`; target under
10%). For a residual agent that includes its IMC base controller: as training
runs it, the IMC's linear law inside the env's compiled hold, and for
comparison stepped by its own ``predict`` at every control period (its share
then printed apart); the residual on the LQR; and for PPO the residual on
``lqr-gentle`` scheduled on the delay estimate (the base of the shipped
``ppo-residual-all``, a compiled step per control period). Then SB3 PPO's
decisions per second on the same agent two ways: the project's batched
training env against SB3's ``DummyVecEnv`` of
``sbw_gym.wrappers.wrap(gym.make(id))`` single envs.

    python benchmarks/training_throughput.py [--ppo-steps 20000] [--sac-steps 3000] [--n-envs 8]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper, VecNormalize

import sbw_gym  # noqa: F401  (registers the ids)
from agents.residual import DEFAULT_BASE
from agents.training.hyperparams import algorithm_kwargs, load_hyperparams
from agents.training.train import build_env
from sbw_gym.features import DEFAULT_DECISION_PERIOD, DEFAULT_HISTORY, HistoryFeatures
from sbw_gym.wrappers import wrap

ENV_ID = "sbw_gym/SteerByWireRandom-v1"
# The base of the shipped ppo-residual-all: lqr-gentle on the online delay estimate (27 observers per row).
ESTIMATE_BASE = "baselines.factories:lqr_gentle_delay_estimate"


class TimedVecEnv(VecEnvWrapper):
    """Accumulates the wall time spent in the wrapped env's reset and step."""

    def __init__(self, venv):
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self):
        start = time.perf_counter()
        obs = self.venv.reset()
        self.seconds += time.perf_counter() - start
        return obs

    def step_wait(self):
        start = time.perf_counter()
        out = self.venv.step_wait()
        self.seconds += time.perf_counter() - start
        return out


class TimedController:
    """A base controller that accumulates the wall time of its ``predict``.

    It offers no ``feedback_loop``, so the adapter steps it at every control period.
    """

    def __init__(self, controller):
        self.controller = controller
        self.seconds = 0.0

    def predict(self, *args, **kwargs):
        start = time.perf_counter()
        out = self.controller.predict(*args, **kwargs)
        self.seconds += time.perf_counter() - start
        return out


def env_share(
    algo: str, timesteps: int, base: str | None = None, per_step: bool = False
) -> tuple[float, float, float, float]:
    """(env seconds, base controller seconds, total seconds, timesteps/s) of training ``algo``.

    With the shipped settings; ``base`` names the baseline a residual agent
    corrects (the IMC runs as its law inside the env's hold), or with
    ``per_step`` by its ``predict`` at every control period (its time, inside
    the env's, then reported apart).
    """
    hp = load_hyperparams(algo, ENV_ID)
    features = HistoryFeatures(
        hp.wrapper.get("history", DEFAULT_HISTORY), hp.wrapper.get("decision_period", DEFAULT_DECISION_PERIOD)
    )
    adapter = build_env(ENV_ID, hp.n_envs, features, hp.env_kwargs, 0.2 if base else 0.0, base, seed=0)
    timer = None
    if per_step:  # the adapter steps its base through a ResidualBase: time (and hide the law of) that one
        timer = adapter._residual.base = TimedController(adapter.base)
    timed = TimedVecEnv(adapter)
    # Warm up: the first calls load the compiled kernels from numba's cache, a one-time cost of the process.
    timed.reset()
    timed.step(np.zeros((hp.n_envs, 1)))
    timed.seconds = 0.0
    if timer:
        timer.seconds = 0.0
    env = VecNormalize(timed, **hp.normalize) if hp.normalize else timed
    kwargs = algorithm_kwargs(hp)
    if "learning_starts" in kwargs:
        kwargs["learning_starts"] = min(kwargs["learning_starts"], timesteps // 5)
    model = {"ppo": PPO, "sac": SAC}[algo](
        hp.policy, env, policy_kwargs=hp.policy_kwargs, device="cpu", seed=0, **kwargs
    )
    start = time.perf_counter()
    model.learn(timesteps)
    total = time.perf_counter() - start
    return timed.seconds, timer.seconds if timer else 0.0, total, model.num_timesteps / total


def ppo_fps(venv, timesteps: int) -> float:
    """SB3 PPO's timesteps per second on ``venv`` (small nets, so the env's cost shows)."""
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=256,
        batch_size=512,
        n_epochs=1,
        device="cpu",
        seed=0,
        policy_kwargs={"net_arch": [32]},
    )
    start = time.perf_counter()
    model.learn(timesteps)
    return model.num_timesteps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ppo-steps", type=int, default=20_000)
    parser.add_argument("--sac-steps", type=int, default=3_000)
    parser.add_argument("--fps-steps", type=int, default=20_000)
    parser.add_argument("--n-envs", type=int, default=8)
    args = parser.parse_args()
    torch.set_num_threads(1)

    for algo, steps in (("ppo", args.ppo_steps), ("sac", args.sac_steps)):
        bases = [(None, False), (DEFAULT_BASE, False), (DEFAULT_BASE, True), ("lqr", False)]
        if algo == "ppo":
            bases.append((ESTIMATE_BASE, False))
        for base_name, per_step in bases:
            env_seconds, base_seconds, total, rate = env_share(algo, steps, base_name, per_step)
            kind = f"residual on {base_name}" if base_name else "plain"
            if per_step:
                kind += " (stepped every control period)"
            base = f", of which the base controller {100 * base_seconds / total:.1f}%" if per_step else ""
            print(
                f"{algo.upper()} {kind}: {steps} timesteps (10 ms decisions) in {total:.1f} s = {rate:.0f}/s; "
                f"env {env_seconds:.2f} s = {100 * env_seconds / total:.1f}% of training time{base}"
            )

    # The same agent two ways: sbw-train's batched env, and what a user builds with SB3 alone, a
    # DummyVecEnv of wrap(gym.make(id)) (decision period, history features, residual base as wrappers).
    n = args.n_envs
    for residual in (None, "baselines.factories:lqr"):
        ours = build_env(ENV_ID, n, HistoryFeatures(), {}, 0.2 if residual else 0.0, residual, seed=0)
        dummy = DummyVecEnv([lambda residual=residual: wrap(gym.make(ENV_ID), residual=residual) for _ in range(n)])
        ours_fps, dummy_fps = ppo_fps(ours, args.fps_steps), ppo_fps(dummy, args.fps_steps)
        kind = "residual on the LQR" if residual else "plain"
        print(
            f"SB3 PPO decisions/s, {kind}, {n} envs: sbw-train's batched env {ours_fps:.0f}, DummyVecEnv of "
            f"wrap(gym.make) {dummy_fps:.0f} ({ours_fps / dummy_fps:.2f}x)"
        )


if __name__ == "__main__":
    main()
