"""The Q-network of the paper's Fig. 4: state (36) -> 256 -> 256 -> one Q-value per action, ReLU between.

Weights start N(0, 0.01) as the paper says (Sec. 2.3.1), biases zero; Xavier and He are the
alternatives it names as future work, here for the initialisation ablation of notebook 07.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from rivernav.errors import RivernavError


def init_std(init: str, fan_in: int, fan_out: int, std: float = 0.01) -> float:
    """Standard deviation of a layer's initial weights under `init` (normal draws for all three)."""
    if init == "normal":
        return std
    if init == "xavier":  # Glorot & Bengio 2010: keeps activation variance equal forward and backward
        return math.sqrt(2.0 / (fan_in + fan_out))
    if init == "he":  # He et al. 2015: keeps variance through ReLU, which zeroes half the inputs
        return math.sqrt(2.0 / fan_in)
    raise RivernavError(f"unknown init {init!r}; use 'normal', 'xavier' or 'he'")


class QNetwork(nn.Module):
    """A multilayer perceptron from observations (..., obs_dim) to Q-values (..., n_actions)."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        hidden_sizes: tuple[int, ...] = (256, 256),
        init: str = "normal",
        std: float = 0.01,
        generator: torch.Generator | None = None,
    ):
        super().__init__()
        if obs_dim < 1 or n_actions < 1:
            raise RivernavError(f"QNetwork needs obs_dim >= 1 and n_actions >= 1, got {obs_dim}, {n_actions}")
        sizes = [obs_dim, *hidden_sizes, n_actions]
        layers: list[nn.Module] = []
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            layers += [nn.Linear(fan_in, fan_out), nn.ReLU()]
        self.layers = nn.Sequential(*layers[:-1])  # no activation on the output: Q-values are unbounded
        self.obs_dim, self.n_actions = obs_dim, n_actions
        self.reset_parameters(init, std, generator)

    @property
    def linears(self) -> list[nn.Linear]:
        return [m for m in self.layers if isinstance(m, nn.Linear)]

    @torch.no_grad()
    def reset_parameters(self, init: str, std: float = 0.01, generator: torch.Generator | None = None) -> None:
        """Draw every weight from N(0, init_std(...)) with `generator`; zero every bias."""
        for layer in self.linears:
            layer.weight.normal_(0.0, init_std(init, layer.in_features, layer.out_features, std), generator=generator)
            layer.bias.zero_()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.layers(obs)

    @torch.no_grad()
    def activation_stds(self, obs: torch.Tensor) -> list[float]:
        """Standard deviation of each Linear layer's output over a batch: how the init scales the signal."""
        stds, x = [], obs
        for module in self.layers:
            x = module(x)
            if isinstance(module, torch.nn.Linear):
                stds.append(float(x.std()))
        return stds
