"""Intrinsic Curiosity Module (Pathak, Agrawal, Efros and Darrell, ICML 2017)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Unpack

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_int, check_positive, check_probability
from sgeval.errors import ConfigError, describe
from sgeval.rewards._encoding import ActionEncoder, ObsEncoder
from sgeval.rewards._torch import (
    build_encoder,
    build_mlp,
    check_encoder,
    clone_state,
    deterministic,
    import_torch,
    load_torch_state,
)
from sgeval.rewards.base import IntrinsicReward, RewardOptions, TransitionBatch, check_state_keys

__all__ = ["ICMReward"]


class ICMReward(IntrinsicReward):
    """Curiosity as the error of a forward model in a learned feature space.

    Networks (float32 MLPs on the CPU, built in :meth:`reset` from the seed):

    * encoder ``phi``: observation features -> ``feature_dim`` (a Box observation is
      flattened, a uint8 image scaled to ``[0, 1]``, a Discrete one one-hot encoded, or
      pass ``obs_encoder``); an MLP, or with ``encoder="cnn"`` the Nature CNN (for image
      observations of at least 36x36 pixels);
    * forward model ``f(phi(s), a) -> phi(s')`` (a Discrete action is one-hot);
    * inverse model ``g(phi(s), phi(s')) -> a``: logits with a cross-entropy loss for a
      Discrete action, the action itself with half the squared error for a Box action.

    Reward: ``eta / 2 * ||f(phi(s), a) - phi(s')||^2`` per transition.

    :meth:`update` takes ``n_epochs`` full-batch Adam steps on the batch's valid
    transitions, minimising ``(1 - beta) * L_inverse + beta * L_forward`` with
    ``L_forward = mean(1/2 ||f - phi(s')||^2)``. As in Pathak et al. (2017), the joint
    loss trains the encoder: both losses reach ``phi``. With ``detach_forward=True``
    the forward loss sees the features detached, so only the inverse model shapes them
    (this module's behaviour before 0.2; it keeps the encoder from shrinking the
    features to make the forward error small, at the price of departing from the
    paper).

    Components: ``"forward_error"`` (``1/2 ||f - phi(s')||^2``, without ``eta``) and
    ``"inverse_loss"`` (the per-transition inverse loss).

    Args:
        observation_space: a gymnasium ``Box`` or ``Discrete`` space (any space when
            ``obs_encoder`` is given).
        action_space: a gymnasium ``Box`` or ``Discrete`` space.
        feature_dim: size of ``phi``.
        hidden_dim: width of the hidden layer of every network.
        beta: weight of the forward loss, in ``[0, 1]`` (paper: 0.2).
        eta: reward scale ``eta`` (> 0).
        lr: Adam learning rate (> 0).
        n_epochs: gradient steps per :meth:`update` (>= 1).
        obs_encoder: optional ``(N, *obs_shape) -> (N, encoded_dim)`` replacing the default
            flatten / one-hot encoding (e.g. a custom one-hot of a structured observation).
        encoded_dim: the width ``obs_encoder`` returns (required with it).
        encoder: ``"mlp"`` (default) or ``"cnn"`` (Nature CNN, image observations only).
        detach_forward: stop the forward loss's gradient at the features (see above).
        weight, decay, normalize: see :class:`~sgeval.rewards.base.IntrinsicReward`.
    """

    name: ClassVar[str] = "icm"
    component_names: ClassVar[tuple[str, ...]] = ("forward_error", "inverse_loss")

    def __init__(
        self,
        observation_space: Any,
        action_space: Any,
        *,
        feature_dim: int = 32,
        hidden_dim: int = 64,
        beta: float = 0.2,
        eta: float = 1.0,
        lr: float = 1e-3,
        n_epochs: int = 1,
        obs_encoder: Callable[[NDArray[Any]], Any] | None = None,
        encoded_dim: int | None = None,
        encoder: str = "mlp",
        detach_forward: bool = False,
        **options: Unpack[RewardOptions],
    ) -> None:
        super().__init__(**options)
        self._obs_enc = ObsEncoder(observation_space, obs_encoder, encoded_dim)
        self._act_enc = ActionEncoder(action_space)
        self.observation_space = observation_space
        self.action_space = action_space
        self.feature_dim = check_int("feature_dim", feature_dim, minimum=1)
        self.hidden_dim = check_int("hidden_dim", hidden_dim, minimum=1)
        self.beta = check_probability("beta", beta)
        self.eta = check_positive("eta", eta)
        self.lr = check_positive("lr", lr)
        self.n_epochs = check_int("n_epochs", n_epochs, minimum=1)
        self.obs_encoder = obs_encoder
        self.encoded_dim = encoded_dim
        self.encoder = check_encoder(encoder, obs_encoder, self._obs_enc.obs_shape)
        if not isinstance(detach_forward, bool | np.bool_):
            raise ConfigError(f"detach_forward must be a bool, got {describe(detach_forward)}")
        self.detach_forward = bool(detach_forward)
        self._nets: dict[str, Any] = {}
        self._optimizer: Any = None

    def _reset(self, seed: int) -> None:
        with deterministic() as torch:
            gen = torch.Generator().manual_seed(seed)
            f, h, a = self.feature_dim, self.hidden_dim, self._act_enc.dim
            self._nets = {
                "encoder": build_encoder(
                    self.encoder, self._obs_enc.obs_shape, self._obs_enc.dim, [h, f], gen
                ),
                "forward": build_mlp([f + a, h, f], gen),
                "inverse": build_mlp([2 * f, h, a], gen),
            }
            params = [p for net in self._nets.values() for p in net.parameters()]
            self._optimizer = torch.optim.Adam(params, lr=self.lr)

    def _tensors(self, batch: TransitionBatch, valid: NDArray[np.bool_]) -> tuple[Any, ...]:
        """Encoded (obs, next_obs, action features, action targets) of the valid rows."""
        torch = import_torch()
        obs = self._obs_enc(batch.obs[valid], "obs")
        nxt = self._obs_enc(batch.next_obs[valid], "next_obs")
        acts = batch.actions[valid]
        a_feat = self._act_enc(acts)
        target = self._act_enc.indices(acts) if self._act_enc.discrete else a_feat
        return (
            torch.from_numpy(obs),
            torch.from_numpy(nxt),
            torch.from_numpy(a_feat),
            torch.from_numpy(np.ascontiguousarray(target)),
        )

    def _losses(self, torch: Any, obs: Any, nxt: Any, a_feat: Any, target: Any) -> tuple[Any, Any]:
        """Per-transition (forward error, inverse loss), shape ``(N,)`` each."""
        phi = self._nets["encoder"](obs)
        phi_next = self._nets["encoder"](nxt)
        phi_f, phi_next_f = (
            (phi.detach(), phi_next.detach()) if self.detach_forward else (phi, phi_next)
        )
        pred = self._nets["forward"](torch.cat([phi_f, a_feat], dim=1))
        forward_error = 0.5 * ((pred - phi_next_f) ** 2).sum(dim=1)
        out = self._nets["inverse"](torch.cat([phi, phi_next], dim=1))
        if self._act_enc.discrete:
            inverse = torch.nn.functional.cross_entropy(out, target, reduction="none")
        else:
            inverse = 0.5 * ((out - target) ** 2).sum(dim=1)
        return forward_error, inverse

    def _compute(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        shape = (batch.n_steps, batch.n_envs)
        valid = batch.valid_mask
        fwd = np.zeros(shape, dtype=np.float64)
        inv = np.zeros(shape, dtype=np.float64)
        if valid.any():
            with deterministic() as torch, torch.no_grad():
                f_err, i_loss = self._losses(torch, *self._tensors(batch, valid))
            fwd[valid] = f_err.numpy().astype(np.float64)
            inv[valid] = i_loss.numpy().astype(np.float64)
        return self.eta * fwd, {"forward_error": fwd, "inverse_loss": inv}

    def _update(self, batch: TransitionBatch) -> None:
        with deterministic() as torch:
            tensors = self._tensors(batch, batch.valid_mask)
            for _ in range(self.n_epochs):
                f_err, i_loss = self._losses(torch, *tensors)
                loss = (1.0 - self.beta) * i_loss.mean() + self.beta * f_err.mean()
                self._optimizer.zero_grad()
                loss.backward()
                self._optimizer.step()

    def _state_dict(self) -> dict[str, Any]:
        out = {name: clone_state(net.state_dict()) for name, net in self._nets.items()}
        out["optimizer"] = clone_state(self._optimizer.state_dict())
        return out

    def _load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_state_keys("state['module']", state, (*self._nets, "optimizer"))
        for name, net in self._nets.items():
            load_torch_state(f"state['module'][{name!r}]", net, state[name])
        load_torch_state("state['module']['optimizer']", self._optimizer, state["optimizer"])
