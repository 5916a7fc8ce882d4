"""Random Network Distillation (Burda, Edwards, Storkey and Klimov, 2018)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_int, check_positive
from sgeval.errors import ConfigError, describe
from sgeval.rewards._encoding import ObsEncoder
from sgeval.rewards._torch import build_mlp, clone_state, deterministic
from sgeval.rewards.base import IntrinsicReward, TransitionBatch
from sgeval.rewards.moments import PRIOR_COUNT, combine_moments

__all__ = ["RNDReward"]


class RNDReward(IntrinsicReward):
    """Novelty as the error of a predictor trained to imitate a fixed random network.

    Reward: ``||p(x) - t(x)||^2`` with ``x`` the normalised next observation, ``t`` a
    random target network that never trains and ``p`` a predictor trained on the
    visited observations (both float32 MLPs built in :meth:`reset` from the seed).

    Observation normalisation (``normalize_obs``, on by default as in the paper):
    ``x = clip((obs - mean) / std, -obs_clip, obs_clip)`` with per-feature running
    moments. They start from the prior (mean 0, variance 1, weight ``1e-4``) and
    :meth:`update` advances them with the batch's next observations before it trains
    the predictor; :meth:`compute` only reads them. (The paper first runs a random
    agent for a few steps to initialise them: call :meth:`update` on such a warm-up
    batch to do the same.)

    Reward normalisation (``normalize``, on by default as in the paper): division by
    the running std of the raw rewards (the paper divides by the running std of the
    discounted intrinsic *return*; this module sees no returns, so it uses the
    rewards). The paper also trains the predictor on a random share of each batch;
    here :meth:`update` takes ``n_epochs`` full-batch Adam steps on every valid
    transition.

    Component: ``"prediction_error"`` (the raw reward ``||p(x) - t(x)||^2``).

    Args:
        observation_space: a gymnasium ``Box`` or ``Discrete`` space (any space when
            ``obs_encoder`` is given); a Discrete observation is one-hot encoded.
        feature_dim: output width of the target and predictor.
        hidden_dim: hidden width (the target has one hidden layer, the predictor two).
        lr: Adam learning rate (> 0).
        n_epochs: gradient steps per :meth:`update` (>= 1).
        normalize_obs: whiten and clip the observations.
        obs_clip: clip bound of the whitened observations (> 0; paper: 5).
        obs_encoder, encoded_dim: as in :class:`~sgeval.rewards.icm.ICMReward`.
        weight, decay: see :class:`~sgeval.rewards.base.IntrinsicReward`.
        normalize: divide by the running std of the raw rewards (default ``True``).
    """

    name: ClassVar[str] = "rnd"
    component_names: ClassVar[tuple[str, ...]] = ("prediction_error",)

    def __init__(
        self,
        observation_space: Any,
        *,
        feature_dim: int = 32,
        hidden_dim: int = 64,
        lr: float = 1e-3,
        n_epochs: int = 1,
        normalize_obs: bool = True,
        obs_clip: float = 5.0,
        obs_encoder: Callable[[NDArray[Any]], Any] | None = None,
        encoded_dim: int | None = None,
        weight: float = 1.0,
        decay: float = 0.0,
        normalize: bool = True,
    ) -> None:
        super().__init__(weight=weight, decay=decay, normalize=normalize)
        self._obs_enc = ObsEncoder(observation_space, obs_encoder, encoded_dim)
        self.observation_space = observation_space
        self.feature_dim = check_int("feature_dim", feature_dim, minimum=1)
        self.hidden_dim = check_int("hidden_dim", hidden_dim, minimum=1)
        self.lr = check_positive("lr", lr)
        self.n_epochs = check_int("n_epochs", n_epochs, minimum=1)
        if not isinstance(normalize_obs, bool | np.bool_):
            raise ConfigError(f"normalize_obs must be a bool, got {describe(normalize_obs)}")
        self.normalize_obs = bool(normalize_obs)
        self.obs_clip = check_positive("obs_clip", obs_clip)
        self.obs_encoder = obs_encoder
        self.encoded_dim = encoded_dim
        self._target: Any = None
        self._predictor: Any = None
        self._optimizer: Any = None
        self._obs_mean = np.zeros(self._obs_enc.dim)
        self._obs_var = np.ones(self._obs_enc.dim)
        self._obs_count = PRIOR_COUNT

    def _reset(self, seed: int) -> None:
        with deterministic() as torch:
            gen = torch.Generator().manual_seed(seed)
            d, h, f = self._obs_enc.dim, self.hidden_dim, self.feature_dim
            self._target = build_mlp([d, h, f], gen)
            self._target.requires_grad_(False)
            self._predictor = build_mlp([d, h, h, f], gen)
            self._optimizer = torch.optim.Adam(self._predictor.parameters(), lr=self.lr)
        self._obs_mean = np.zeros(self._obs_enc.dim)
        self._obs_var = np.ones(self._obs_enc.dim)
        self._obs_count = PRIOR_COUNT

    def _inputs(self, next_obs: NDArray[Any]) -> NDArray[np.float32]:
        x = self._obs_enc(next_obs, "next_obs").astype(np.float64)
        if self.normalize_obs:
            x = np.clip(
                (x - self._obs_mean) / np.sqrt(self._obs_var + 1e-8), -self.obs_clip, self.obs_clip
            )
        return x.astype(np.float32)

    def _errors(self, torch: Any, x: Any) -> Any:
        return ((self._predictor(x) - self._target(x)) ** 2).sum(dim=1)

    def _compute(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        valid = batch.valid_mask
        err = np.zeros((batch.n_steps, batch.n_envs), dtype=np.float64)
        if valid.any():
            x = self._inputs(batch.next_obs[valid])
            with deterministic() as torch, torch.no_grad():
                err[valid] = self._errors(torch, torch.from_numpy(x)).numpy().astype(np.float64)
        return err, {"prediction_error": err}

    def _update(self, batch: TransitionBatch) -> None:
        next_obs = batch.next_obs[batch.valid_mask]
        if self.normalize_obs:
            feats = self._obs_enc(next_obs, "next_obs").astype(np.float64)
            self._obs_mean, self._obs_var, self._obs_count = combine_moments(
                self._obs_mean,
                self._obs_var,
                self._obs_count,
                feats.mean(axis=0),
                feats.var(axis=0),
                float(len(feats)),
            )
        x = self._inputs(next_obs)
        with deterministic() as torch:
            xt = torch.from_numpy(x)
            for _ in range(self.n_epochs):
                loss = self._errors(torch, xt).mean()
                self._optimizer.zero_grad()
                loss.backward()
                self._optimizer.step()

    def _state_dict(self) -> dict[str, Any]:
        return {
            "target": clone_state(self._target.state_dict()),
            "predictor": clone_state(self._predictor.state_dict()),
            "optimizer": clone_state(self._optimizer.state_dict()),
            "obs_mean": self._obs_mean.copy(),
            "obs_var": self._obs_var.copy(),
            "obs_count": self._obs_count,
        }

    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        self._target.load_state_dict(state["target"])
        self._predictor.load_state_dict(state["predictor"])
        self._optimizer.load_state_dict(state["optimizer"])
        self._obs_mean = np.array(state["obs_mean"], dtype=np.float64)
        self._obs_var = np.array(state["obs_var"], dtype=np.float64)
        self._obs_count = float(state["obs_count"])
