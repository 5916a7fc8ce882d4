"""SGE on a Gymnasium vector env: the vector wrapper (batched) against per-env wrappers.

Both paths run ``n_envs`` ``sgeval/VibrationGrid-v0`` sub-envs (100 sensor inputs per
action) in a ``gymnasium.vector.SyncVectorEnv`` with ``SGEReward()`` (proposed method,
SVR predictor):

* ``batched``: ``VectorIntrinsicRewardWrapper(SyncVectorEnv(...), SGEReward)``: one
  ``compute`` per vector step, the sub-envs' actions evaluated side by side in threads
  (``BatchedSensorEvaluator``);
* ``loop``: ``SyncVectorEnv([IntrinsicRewardWrapper(env, SGEReward), ...])``: each
  sub-env evaluates its own action, one after another;
* ``env only``: the bare ``SyncVectorEnv``, for the cost of the envs themselves.

The three take turns step by step with the same seeds and actions, so load on the
machine hits them alike, and the rewards of ``batched`` and ``loop`` are checked to be
equal bit for bit at every step. The run stops after ``--seconds`` of timed work.

    python benchmarks/bench_vector_sge.py [--envs 16] [--seconds 40] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import time
from typing import Any

import numpy as np
from gymnasium.vector import SyncVectorEnv

from sgeval.envs import VibrationGrid
from sgeval.rewards import SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper, VectorIntrinsicRewardWrapper


def load() -> str:
    """The ``uptime`` line (or the load averages where there is no ``uptime``)."""
    if shutil.which("uptime"):
        return subprocess.run(
            ["uptime"], capture_output=True, text=True, check=False
        ).stdout.strip()
    return "load average: " + ", ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=40.0, help="timed work, all paths")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(f"before: {load()}")
    print(f"{os.cpu_count()} cores; {args.envs} sub-envs, 100 inputs per action, SVR predictor")
    n = args.envs
    paths: dict[str, Any] = {
        "batched": VectorIntrinsicRewardWrapper(
            SyncVectorEnv([VibrationGrid for _ in range(n)]), SGEReward
        ),
        "loop": SyncVectorEnv(
            [lambda: IntrinsicRewardWrapper(VibrationGrid(), SGEReward) for _ in range(n)]
        ),
        "env only": SyncVectorEnv([VibrationGrid for _ in range(n)]),
    }
    for env in paths.values():
        env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    n_actions = int(paths["env only"].single_action_space.n)

    def step_all(actions: Any, timed: dict[str, float] | None) -> None:
        rewards = {}
        for name, env in paths.items():
            t0 = time.perf_counter()
            rewards[name] = env.step(actions)[1]
            if timed is not None:
                timed[name] += time.perf_counter() - t0
        if not np.array_equal(rewards["batched"], rewards["loop"]):
            raise AssertionError("batched and loop rewards differ")

    step_all(rng.integers(0, n_actions, size=n), None)  # compile, start the threads
    timed = dict.fromkeys(paths, 0.0)
    steps = 0
    while sum(timed.values()) < args.seconds:
        step_all(rng.integers(0, n_actions, size=n), timed)
        steps += 1
    env_steps = steps * n
    for name, seconds in timed.items():
        print(f"  {name:8} {env_steps / seconds:8.1f} env-steps/s  ({seconds:.1f} s)")
    print(
        f"  batched / loop: {timed['loop'] / timed['batched']:.2f}x over {steps} vector steps "
        f"(rewards equal bit for bit: yes)"
    )
    print(f"after:  {load()}")
    for env in paths.values():
        env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
