"""Score a run's checkpoints on a validation set of held references, to pick one by it.

::

    python research/archive/ppo_residual_robust_selection/select_checkpoints.py RUN_DIR \
        [--model DIR] [--every 400000] [--out DIR]

Validation: 50 episodes (seeds 100000-100049, the validation seeds, apart from
the comparison's) of the training env's randomized plant and delay with
random ramps and steps only, the references that end in a hold, where the
seeds of one configuration differ most. Prints each checkpoint's mean error
as a ratio to the IMC's on the same episodes and copies every scored
checkpoint into ``--out`` as a model folder that ``research.compare`` loads.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import gymnasium as gym

import agents
from baselines import make_policy
from research.compare import score
from sbw_gym.references import RandomReference

SEEDS = range(100_000, 100_050)


def main() -> None:
    """Score, copy and print every checkpoint at a multiple of ``--every``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="a training run's folder (with checkpoints/ and model/)")
    parser.add_argument("--model", type=Path, help="the run's final model folder (default: RUN_DIR/model)")
    parser.add_argument("--every", type=int, default=400_000, help="score the checkpoints at multiples of this")
    parser.add_argument("--out", type=Path, default=Path("runs/checkpoints"))
    args = parser.parse_args()
    training = gym.spec("sbw_gym/SteerByWireRandomPlant-v1").kwargs
    kwargs = {**training, "reference": RandomReference(kinds=("ramp", "step"))}
    imc = score(lambda env: make_policy("imc-allpole", env), kwargs, SEEDS)["mean_abs_error"]
    metadata = json.loads(((args.model or args.run / "model") / "metadata.json").read_text())
    checkpoints = args.run / "checkpoints"
    steps = sorted(int(p.name.split("_")[1]) for p in checkpoints.glob("model_*_steps.zip"))
    for step in (s for s in steps if s % args.every == 0):
        folder = args.out / f"{args.run.name}-{step}"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copy(checkpoints / f"model_{step}_steps.zip", folder / "model.zip")
        shutil.copy(checkpoints / f"model_vecnormalize_{step}_steps.pkl", folder / "vecnormalize.pkl")
        (folder / "metadata.json").write_text(json.dumps({**metadata, "name": folder.name, "timesteps": step}))
        error = score(lambda env, folder=folder: agents.make(env, name=str(folder)), kwargs, SEEDS)["mean_abs_error"]
        print(f"{folder}  {error / imc:.3f}x the IMC", flush=True)


if __name__ == "__main__":
    main()
