"""One TD step written out in NumPy: the forward pass, the backward pass and Adam, on views of torch's weights.

The maths is `DQNAgent.td_loss` followed by autograd and `torch.optim.Adam` at PyTorch's defaults
(betas 0.9 and 0.999, eps 1e-8, no weight decay), for the MLP of `QNetwork` (Linear, ReLU, ..., Linear); the
target and the loss are `rivernav.dqn.td`'s, the ones `DQNAgent.td_loss` calls:

    forward   h_0 = s,  h_k = relu(W_k h_(k-1) + b_k),  Q = W_L h_(L-1) + b_L
    target    y = r + gamma * (1 - terminated) * max_a' Q_target(s', a')      (`td.td_target`)
    loss      L = (1/B) sum_i (Q(s_i, a_i) - y_i)^2                             (`td.td_loss`)
    backward  delta_L = dL/dQ: 2 (Q(s_i, a_i) - y_i) / B in the taken action's column, 0 elsewhere;
              dW_k = delta_k^T h_(k-1),  db_k = sum_i delta_k,  delta_(k-1) = (delta_k W_k) * [h_(k-1) > 0]
    Adam      m <- b1 m + (1 - b1) g,  v <- b2 v + (1 - b2) g^2,
              p <- p - (lr / (1 - b1^t)) m / (sqrt(v) / sqrt(1 - b2^t) + eps)

Why by hand: with a batch of 32 and layers 256 wide, torch spends several times the arithmetic on
per-operator overhead (dispatch, the autograd graph, fresh gradient and temporary tensors). Here every
buffer is allocated once and a step is a few dozen BLAS and in-place NumPy calls. The weights stay torch
Parameters (the networks, checkpoints and greedy acting are unchanged): the arrays here are views of
their memory, so each update is in the networks at once. `tests/test_dqn.py` holds every step of a Table 1
run equal to the torch reference's (autograd + torch.optim.Adam) to float32 rounding.

Equal steps, not equal runs: where a hidden unit's pre-activation on a sample comes within ~1e-9 of zero,
float32 rounding decides which side of the ReLU it is on, that step's gradients differ in that unit, and
Adam (which scales every weight's step to ~lr) carries the difference on. Two runs of the same seed, one
per learner, then part like two seeds; torch's fused and single-tensor Adam part the same way.
"""

from __future__ import annotations

import ctypes
import math
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import numpy as np
from torch import nn

from rivernav.dqn.buffer import Batch
from rivernav.dqn.td import td_loss, td_target
from rivernav.errors import RivernavError


def weight_views(net: nn.Module) -> list[np.ndarray]:
    """NumPy views (no copy) of a network's parameters in order: W_1, b_1, W_2, b_2, ..."""
    return [p.detach().numpy() for p in net.parameters()]


class NumpyAdamTD:
    """The TD step on `online`, targets from `target`, with its own Adam moments (the optimiser's whole state)."""

    def __init__(self, online: nn.Module, target: nn.Module, gamma: float, learning_rate: float,
                 betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8):
        self.online_net, self.target_net = online, target
        self.gamma, self.lr, (self.beta1, self.beta2), self.eps = float(gamma), float(learning_rate), betas, eps
        self.online, self.target = weight_views(online), weight_views(target)
        self.m = [np.zeros_like(p) for p in self.online]
        self.v = [np.zeros_like(p) for p in self.online]
        self.grads = [np.zeros_like(p) for p in self.online]
        self.scratch = [np.zeros_like(p) for p in self.online]
        self.steps = 0
        self._buffers: dict[int, dict] = {}

    def refresh_views(self) -> None:
        """Views again after the networks' tensors were replaced (load_state_dict copies in place: no need)."""
        self.online, self.target = weight_views(self.online_net), weight_views(self.target_net)

    # --- the step ---
    def step(self, batch: Batch) -> float:
        """One gradient step on `batch`; returns the loss before it (as `DQNAgent.learn`)."""
        if self.online[0].ctypes.data != self.online_net.layers[0].weight.data_ptr():
            self.refresh_views()
        buf = self._buffers_for(len(batch.actions))
        rows, taken = buf["rows"], batch.actions
        next_q = self._forward(self.target, batch.next_obs, buf["target"])[-1]
        y = td_target(batch.rewards, batch.terminated.astype(np.float32), next_q, self.gamma, np).astype(
            np.float32, copy=False)
        acts = self._forward(self.online, batch.obs, buf["online"])
        q_taken = acts[-1][rows, taken]
        loss = td_loss(q_taken, y)
        error = q_taken - y  # dL/dQ = 2 error / B in the taken action's column (`td.td_loss`'s gradient)
        delta = buf["delta_out"]
        delta.fill(0.0)
        delta[rows, taken] = error * np.float32(2.0 / len(taken))
        self._backward(batch.obs, acts, delta, buf["delta"])
        self._adam()
        return loss

    def _forward(self, params: list[np.ndarray], x: np.ndarray, out: list[np.ndarray]) -> list[np.ndarray]:
        """Each layer's output into `out` (ReLU applied in place on the hidden ones); returns `out`."""
        n = len(out)
        for k in range(n):
            np.matmul(x, params[2 * k].T, out=out[k])
            out[k] += params[2 * k + 1]
            if k < n - 1:
                np.maximum(out[k], 0.0, out=out[k])
            x = out[k]
        return out

    def _backward(self, obs: np.ndarray, acts: list[np.ndarray], delta: np.ndarray, deltas: list[np.ndarray]):
        """Gradients of the loss into `self.grads`, from delta = dL/dQ back to the first layer."""
        for k in range(len(acts) - 1, -1, -1):
            below = acts[k - 1] if k > 0 else obs
            np.matmul(delta.T, below, out=self.grads[2 * k])
            np.sum(delta, axis=0, out=self.grads[2 * k + 1])
            if k > 0:
                nxt = deltas[k - 1]
                np.matmul(delta, self.online[2 * k], out=nxt)
                nxt *= below > 0  # ReLU's derivative: 1 where the unit was active, 0 where it was cut
                delta = nxt

    def _adam(self) -> None:
        self.steps += 1
        b1, b2 = self.beta1, self.beta2
        step_size = self.lr / (1.0 - b1**self.steps)
        root_bc2 = math.sqrt(1.0 - b2**self.steps)
        for p, g, m, v, tmp in zip(self.online, self.grads, self.m, self.v, self.scratch, strict=True):
            m *= b1
            np.multiply(g, 1.0 - b1, out=tmp)
            m += tmp
            v *= b2
            np.multiply(g, g, out=tmp)
            tmp *= 1.0 - b2
            v += tmp
            np.sqrt(v, out=tmp)
            tmp /= root_bc2
            tmp += self.eps
            np.divide(m, tmp, out=tmp)
            tmp *= step_size
            p -= tmp

    def _buffers_for(self, batch_size: int) -> dict:
        """Activation and delta buffers for one batch size, allocated on its first use."""
        if batch_size not in self._buffers:
            widths = [w.shape[0] for w in self.online[::2]]
            self._buffers[batch_size] = {
                "rows": np.arange(batch_size),
                "online": [np.zeros((batch_size, n), np.float32) for n in widths],
                "target": [np.zeros((batch_size, n), np.float32) for n in widths],
                "delta": [np.zeros((batch_size, n), np.float32) for n in widths[:-1]],
                "delta_out": np.zeros((batch_size, widths[-1]), np.float32),
            }
        return self._buffers[batch_size]

    # --- persistence ---
    def state_dict(self) -> dict:
        return {"kind": "numpy_adam", "steps": self.steps, "m": [m.copy() for m in self.m],
                "v": [v.copy() for v in self.v], "lr": self.lr, "betas": (self.beta1, self.beta2), "eps": self.eps}

    def load_state_dict(self, state: dict) -> None:
        if state.get("kind") != "numpy_adam":
            raise RivernavError("this optimiser state is not NumpyAdamTD's (it has no kind 'numpy_adam')")
        for mine, saved in ((self.m, state["m"]), (self.v, state["v"])):
            for target, values in zip(mine, saved, strict=True):
                target[...] = np.asarray(values)
        self.steps = int(state["steps"])


# numpy's OpenBLAS exports its thread-count functions under one of these names (pip wheels: the first).
_OPENBLAS_SYMBOLS = (("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
                     ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
                     ("openblas_set_num_threads", "openblas_get_num_threads"))


@lru_cache(maxsize=1)
def _openblas_threads():
    """(set, get) for numpy's OpenBLAS thread count, or None where numpy links another BLAS."""
    libs = Path(np.__file__).parent.parent / "numpy.libs"
    for path in sorted(libs.glob("*openblas*.so*")) if libs.is_dir() else ():
        lib = ctypes.CDLL(str(path))
        for set_name, get_name in _OPENBLAS_SYMBOLS:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                setter, getter = getattr(lib, set_name), getattr(lib, get_name)
                setter.argtypes, getter.restype = [ctypes.c_int], ctypes.c_int
                return setter, getter
    return None


@contextmanager
def blas_threads(n: int):
    """numpy's OpenBLAS on `n` threads inside the block, its setting restored after.

    A batch-32 product is too small to share: on a busy 2-core machine a second BLAS thread spinning for
    its part made a NumPy TD step over ten times slower than one thread. (Without OpenBLAS: no change.)
    """
    calls = _openblas_threads()
    previous = calls[1]() if calls else n
    if previous == n:
        yield
        return
    calls[0](n)
    try:
        yield
    finally:
        calls[0](previous)
