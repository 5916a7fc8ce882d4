"""CleanRL-style PPO with an intrinsic reward, in one file.

PPO (clipped objective, GAE, one network with a policy and a value head) on a
Gymnasium vector env, with ``--intrinsic none|count|icm|rnd|sge``. The intrinsic
rewards are computed over each whole rollout, ``(num_steps, num_envs)`` at once,
after it is collected and before the update (the module then trains on it), and
added to the task rewards with weight ``--intrinsic-coef``.

The env is a ``SyncVectorEnv`` in ``SAME_STEP`` autoreset mode, so every step is a
real transition: a finished env's true last observation is ``infos["final_obs"]``.
Discrete observations are one-hot encoded for the agent; SGE reads the sensor
inputs from ``infos["sensor"]``.

Run::

    python examples/cleanrl_ppo_intrinsic.py --intrinsic sge --total-timesteps 20000

Needs ``pip install sgeval[torch]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from torch import nn
from torch.distributions.categorical import Categorical

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from sgeval.rewards import (
    CountReward,
    ICMReward,
    IntrinsicReward,
    RNDReward,
    SGEReward,
    TransitionBatch,
)

INTRINSIC = ("none", "count", "icm", "rnd", "sge")


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default="sgeval/VibrationGrid-v0")
    p.add_argument("--intrinsic", default="sge", choices=INTRINSIC)
    p.add_argument("--intrinsic-coef", type=float, default=1.0, help="weight of the bonus")
    p.add_argument("--sge-predictor", default="svr", help="SGE predictor name (e.g. last)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--total-timesteps", type=int, default=20000)
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--num-steps", type=int, default=128, help="steps per env per rollout")
    p.add_argument("--learning-rate", type=float, default=2.5e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=4)
    p.add_argument("--update-epochs", type=int, default=4)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument(
        "--torch-threads", type=int, default=1, help="torch threads (small nets: 1 is fastest)"
    )
    return p.parse_args(argv)


def obs_features(space: spaces.Space[Any], obs: Any) -> np.ndarray:
    """A batch of observations as float32 features for the agent (Discrete: one-hot)."""
    if isinstance(space, spaces.Discrete):
        out = np.zeros((len(obs), int(space.n)), dtype=np.float32)
        out[np.arange(len(obs)), np.asarray(obs, dtype=np.int64) - int(space.start)] = 1.0
        return out
    return np.asarray(obs, dtype=np.float32).reshape(len(obs), -1)


def make_module(
    name: str, obs_space: spaces.Space[Any], act_space: spaces.Space[Any], predictor: str
) -> IntrinsicReward | None:
    if name == "none":
        return None
    if name == "count":
        return CountReward()
    if name == "icm":
        return ICMReward(obs_space, act_space)
    if name == "rnd":
        return RNDReward(obs_space)
    return SGEReward(predictor=predictor)


class Agent(nn.Module):
    def __init__(self, n_features: int, n_actions: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Linear(n_features, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh()
        )
        self.actor = nn.Linear(64, n_actions)
        self.critic = nn.Linear(64, 1)

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(self.body(x)).squeeze(-1)

    def act(self, x: torch.Tensor, action: torch.Tensor | None = None) -> tuple[torch.Tensor, ...]:
        h = self.body(x)
        dist = Categorical(logits=self.actor(h))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action), dist.entropy(), self.critic(h).squeeze(-1)


def main(argv: Sequence[str] | None = None) -> dict[str, float]:
    """Train; print and return the summary (episodes, mean return, mean intrinsic reward)."""
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    envs = gym.vector.SyncVectorEnv(
        [lambda: gym.make(args.env_id) for _ in range(args.num_envs)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )
    obs_space, act_space = envs.single_observation_space, envs.single_action_space
    assert isinstance(act_space, spaces.Discrete), "this example handles Discrete actions"
    module = make_module(args.intrinsic, obs_space, act_space, args.sge_predictor)
    if module is not None:
        module.reset(args.seed, n_envs=args.num_envs)

    n_features = obs_features(obs_space, envs.observation_space.sample()).shape[1]
    agent = Agent(n_features, int(act_space.n))
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    T, N = args.num_steps, args.num_envs
    batch_size = T * N
    minibatch = max(1, batch_size // args.num_minibatches)
    feats = torch.zeros((T, N, n_features))
    actions = torch.zeros((T, N), dtype=torch.long)
    logprobs, rewards, dones, values = (torch.zeros((T, N)) for _ in range(4))
    raw_obs: list[Any] = []
    raw_next: list[Any] = []
    sensors: list[Any] = []

    obs, _ = envs.reset(seed=args.seed)
    done = torch.zeros(N)
    episode_returns: list[float] = []
    running = np.zeros(N)
    intrinsic_means: list[float] = []
    start = time.time()
    n_updates = max(1, args.total_timesteps // batch_size)
    for _update in range(n_updates):
        raw_obs.clear()
        raw_next.clear()
        sensors.clear()
        for t in range(T):
            x = torch.from_numpy(obs_features(obs_space, obs))
            feats[t], dones[t] = x, done
            with torch.no_grad():
                action, logp, _, value = agent.act(x)
            actions[t], logprobs[t], values[t] = action, logp, value
            next_obs, reward, term, trunc, infos = envs.step(action.numpy())
            real_next = np.array(next_obs, copy=True)
            finished = np.logical_or(term, trunc)
            for i in np.flatnonzero(finished):
                real_next[i] = infos["final_obs"][i]
                episode_returns.append(float(running[i] + reward[i]))
            running = np.where(finished, 0.0, running + reward)
            raw_obs.append(np.array(obs, copy=True))
            raw_next.append(real_next)
            if "sensor" in infos:
                sens = np.array(infos["sensor"], dtype=np.float64)
                for i in np.flatnonzero(finished):
                    sens[i] = infos["final_info"]["sensor"][i]
                sensors.append(sens)
            rewards[t] = torch.as_tensor(reward, dtype=torch.float32)
            obs, done = next_obs, torch.as_tensor(finished, dtype=torch.float32)

        if module is not None:
            batch = TransitionBatch(
                obs=np.stack(raw_obs),
                actions=actions.numpy(),
                next_obs=np.stack(raw_next),
                sensors=np.stack(sensors) if len(sensors) == T else None,
            )
            bonus = module.compute(batch)
            module.update(batch)
            intrinsic_means.append(float(bonus.mean()))
            rewards += args.intrinsic_coef * torch.as_tensor(bonus, dtype=torch.float32)

        # GAE; "dones[t]" marks that obs t starts a new episode (as in CleanRL)
        with torch.no_grad():
            next_value = agent.value(torch.from_numpy(obs_features(obs_space, obs)))
            advantages = torch.zeros((T, N))
            last = torch.zeros(N)
            for t in reversed(range(T)):
                nonterminal = 1.0 - (done if t == T - 1 else dones[t + 1])
                nxt = next_value if t == T - 1 else values[t + 1]
                delta = rewards[t] + args.gamma * nxt * nonterminal - values[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                advantages[t] = last
            returns = advantages + values

        b_x, b_a = feats.reshape(batch_size, -1), actions.reshape(-1)
        b_logp, b_adv = logprobs.reshape(-1), advantages.reshape(-1)
        b_ret = returns.reshape(-1)
        for _epoch in range(args.update_epochs):
            order = torch.randperm(batch_size)
            for lo in range(0, batch_size, minibatch):
                idx = order[lo : lo + minibatch]
                _, newlogp, entropy, newvalue = agent.act(b_x[idx], b_a[idx])
                ratio = (newlogp - b_logp[idx]).exp()
                adv = b_adv[idx]
                adv = (adv - adv.mean()) / (adv.std(unbiased=False) + 1e-8)
                pg_loss = torch.max(
                    -adv * ratio, -adv * torch.clamp(ratio, 1 - args.clip_coef, 1 + args.clip_coef)
                ).mean()
                v_loss = 0.5 * ((newvalue - b_ret[idx]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
    envs.close()

    summary = {
        "steps": float(n_updates * batch_size),
        "episodes": float(len(episode_returns)),
        "mean_return": float(np.mean(episode_returns)) if episode_returns else float("nan"),
        "mean_intrinsic": float(np.mean(intrinsic_means)) if intrinsic_means else 0.0,
        "seconds": time.time() - start,
    }
    print(
        f"PPO + {args.intrinsic} on {args.env_id}: {int(summary['steps'])} steps, "
        f"{int(summary['episodes'])} episodes, mean return {summary['mean_return']:.3f}, "
        f"mean intrinsic {summary['mean_intrinsic']:.4f}, {summary['seconds']:.1f} s"
    )
    return summary


if __name__ == "__main__":
    main()
