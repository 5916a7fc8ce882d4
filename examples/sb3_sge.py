"""Train a Stable-Baselines3 PPO agent on sgeval/VibrationGrid-v0 with the SGE reward.

The SGE intrinsic reward (method "proposed", the paper's SVR predictor and
constants) is added to the task reward by :class:`sgeval.wrappers.IntrinsicRewardWrapper`;
SB3 sees an ordinary Gymnasium env. The grid's observation is a Discrete cell index,
which SB3's PPO one-hot encodes itself. A callback collects the per-step
curiosity / fear values that the wrapper reports in ``info["sge"]``.

Run::

    python examples/sb3_sge.py --steps 20000 --seed 0

Needs ``pip install sgeval[sb3]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import sgeval.envs  # noqa: F401  (registers sgeval/VibrationGrid-v0)
from sgeval.rewards import SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper


class SGELogCallback(BaseCallback):
    """Collects ``info["sge"]`` components and the intrinsic/extrinsic split per step."""

    def __init__(self) -> None:
        super().__init__()
        self.values: dict[str, list[float]] = {
            "curiosity": [],
            "fear": [],
            "E": [],
            "intrinsic": [],
            "extrinsic": [],
        }
        self.episodes = 0

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            sge = info.get("sge")
            if sge is not None:
                for key in ("curiosity", "fear", "E"):
                    self.values[key].append(float(sge[key]))
                self.values["intrinsic"].append(float(info["intrinsic"]))
                self.values["extrinsic"].append(float(info["extrinsic"]))
            self.episodes += int(done)
        return True


def make_env(method: str) -> gym.Env[Any, Any]:
    """VibrationGrid with the SGE reward added (the wrapper's weight is 1, as in the paper)."""
    # SB3 seeds the first reset with PPO's seed; the wrapper then resets SGE with it.
    return IntrinsicRewardWrapper(gym.make("sgeval/VibrationGrid-v0"), SGEReward(method=method))


def main(argv: Sequence[str] | None = None) -> dict[str, float]:
    """Train and print the mean curiosity / fear seen; returns the summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="environment steps")
    parser.add_argument("--seed", type=int, default=0, help="seed of PPO and of the env")
    parser.add_argument(
        "--method", default="proposed", choices=["proposed", "prototype", "previous"]
    )
    parser.add_argument("--n-steps", type=int, default=256, help="PPO rollout length")
    parser.add_argument("--n-epochs", type=int, default=10, help="PPO epochs per rollout")
    args = parser.parse_args(argv)

    env = make_env(args.method)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=args.n_steps,
        batch_size=min(64, args.n_steps),
        n_epochs=args.n_epochs,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    callback = SGELogCallback()
    model.learn(total_timesteps=args.steps, callback=callback)
    env.close()

    v = {k: np.asarray(x) for k, x in callback.values.items()}
    summary = {
        "steps": float(len(v["intrinsic"])),
        "episodes": float(callback.episodes),
        # NaN for the "previous" method, which has no curiosity / fear
        "mean_curiosity": float(np.mean(v["curiosity"])),
        "mean_fear": float(np.mean(v["fear"])),
        "mean_E": float(np.mean(v["E"])),
        "mean_intrinsic": float(np.mean(v["intrinsic"])),
        "mean_extrinsic": float(np.mean(v["extrinsic"])),
    }
    print(
        f"SGE ({args.method}) + PPO on sgeval/VibrationGrid-v0, {int(summary['steps'])} steps, "
        f"{int(summary['episodes'])} episodes, seed {args.seed}"
    )
    for key in ("mean_curiosity", "mean_fear", "mean_E", "mean_intrinsic", "mean_extrinsic"):
        print(f"  {key:15s} {summary[key]:.4f}")
    return summary


if __name__ == "__main__":
    main()
