"""Random Network Distillation (Burda, Edwards, Storkey and Klimov, 2018)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Unpack

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import (
    as_finite_array,
    check_int,
    check_interval,
    check_positive,
)
from sgeval.errors import ConfigError, InputError, describe
from sgeval.rewards._encoding import ObsEncoder
from sgeval.rewards._torch import (
    build_encoder,
    check_encoder,
    clone_state,
    deterministic,
    load_torch_state,
)
from sgeval.rewards.base import IntrinsicReward, RewardOptions, TransitionBatch, check_state_keys
from sgeval.rewards.moments import (
    PRIOR_COUNT,
    RunningMoments,
    combine_moments,
    moments_std,
    update_moments,
)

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
    the running std of the discounted intrinsic *return*, as Burda et al. (2018) do.
    Each env keeps a running return ``G <- gamma * G + r`` of the raw rewards that
    :meth:`compute` sees, in time order and across episode ends (the intrinsic
    stream is non-episodic in the paper); every valid transition's ``G`` enters
    :attr:`moments`, and the batch's rewards are divided by ``sqrt(var(G) + 1e-8)``.
    So with ``normalize=True`` call :meth:`compute` once per transition, in time
    order (as the wrappers and the SB3 callback do); the number of envs is then fixed
    by ``reset(n_envs=...)`` or the first batch, and a batch of another ``n_envs``
    raises :class:`~sgeval.errors.InputError`. The paper also trains the
    predictor on a random share of each batch; here :meth:`update` takes
    ``n_epochs`` full-batch Adam steps on every valid transition.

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
        obs_encoder, encoded_dim, encoder: as in :class:`~sgeval.rewards.icm.ICMReward`
            (``encoder="cnn"``: the Nature CNN as the torso of both networks).
        gamma: discount of the intrinsic return behind ``normalize`` (paper: 0.99).
        weight, decay: see :class:`~sgeval.rewards.base.IntrinsicReward`.
        normalize: divide by the running std of the intrinsic return (default ``True``).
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
        encoder: str = "mlp",
        gamma: float = 0.99,
        **options: Unpack[RewardOptions],
    ) -> None:
        defaults: RewardOptions = {"normalize": True}  # as Burda et al. (2018) do
        super().__init__(**(defaults | options))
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
        self.encoder = check_encoder(encoder, obs_encoder, self._obs_enc.obs_shape)
        self.gamma = check_interval("gamma", gamma, 0.0, 1.0)
        self._returns: NDArray[np.float64] | None = None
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
            shape = self._obs_enc.obs_shape
            self._target = build_encoder(self.encoder, shape, d, [h, f], gen)
            self._target.requires_grad_(False)
            self._predictor = build_encoder(self.encoder, shape, d, [h, h, f], gen)
            self._optimizer = torch.optim.Adam(self._predictor.parameters(), lr=self.lr)
        self._obs_mean = np.zeros(self._obs_enc.dim)
        self._obs_var = np.ones(self._obs_enc.dim)
        self._obs_count = PRIOR_COUNT
        self._returns = None

    def _normalizer(self, raw: NDArray[np.float64], valid: NDArray[np.bool_]) -> float:
        """Advance the per-env discounted returns and their moments; 1 / their std."""
        if self._returns is None:
            self._returns = np.zeros(raw.shape[1], dtype=np.float64)
            self._n_envs = raw.shape[1]  # one return per env from now on (see _compute)
        seen = []
        for t in range(raw.shape[0]):
            ret = np.where(valid[t], self.gamma * self._returns + raw[t], self._returns)
            self._returns = ret
            seen.append(ret[valid[t]])
        self._moments = update_moments(self._moments, np.concatenate(seen))
        return 1.0 / moments_std(self._moments)

    @property
    def returns(self) -> NDArray[np.float64] | None:
        """Per env, the running discounted intrinsic return (None before the first
        normalised batch)."""
        return None if self._returns is None else self._returns.copy()

    @property
    def moments(self) -> RunningMoments:
        """Running moments of the discounted intrinsic returns (``normalize=True``)."""
        return self._moments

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
        if self.normalize and self._n_envs is not None and batch.n_envs != self._n_envs:
            raise InputError(
                f"batch must have n_envs = {self._n_envs} (one running return per env), "
                f"got n_envs = {batch.n_envs}"
            )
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
            "returns": None if self._returns is None else self._returns.copy(),
        }

    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_state_keys(
            "state['module']",
            state,
            ("target", "predictor", "optimizer", "obs_mean", "obs_var", "obs_count", "returns"),
        )
        load_torch_state("state['module']['target']", self._target, state["target"])
        load_torch_state("state['module']['predictor']", self._predictor, state["predictor"])
        load_torch_state("state['module']['optimizer']", self._optimizer, state["optimizer"])
        # validated against the shapes reset() just built (the loader runs on a copy)
        obs_mean = as_finite_array("state['obs_mean']", state["obs_mean"])
        obs_var = as_finite_array("state['obs_var']", state["obs_var"])
        if obs_mean.shape != self._obs_mean.shape or obs_var.shape != self._obs_var.shape:
            raise InputError(
                f"state['obs_mean'] and ['obs_var'] must have shape {self._obs_mean.shape}, "
                f"got {obs_mean.shape} and {obs_var.shape}"
            )
        if np.any(obs_var < 0):
            raise InputError("state['obs_var'] must be >= 0")
        obs_count = check_positive("state['obs_count']", state["obs_count"], allow_zero=True)
        returns = state["returns"]
        n_envs = self._n_envs
        if returns is not None:
            returns = as_finite_array("state['returns']", returns, ndim=1).copy()
            if returns.shape[0] == 0:  # n_envs = 0 would refuse every batch
                raise InputError("state['returns'] must hold one return per env, got none")
            if n_envs is not None and returns.shape != (n_envs,):
                raise InputError(
                    f"state['returns'] must have shape (n_envs,) = ({n_envs},), "
                    f"got shape {returns.shape}"
                )
            n_envs = len(returns)
        self._obs_mean, self._obs_var = obs_mean.copy(), obs_var.copy()
        self._obs_count, self._returns, self._n_envs = obs_count, returns, n_envs
