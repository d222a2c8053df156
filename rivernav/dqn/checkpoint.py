"""Checkpoint files: one `torch.save` dict, written atomically, read back with `weights_only=True`.

Only plain containers, numbers, strings and tensors go in (NumPy arrays are stored as tensors), so
loading never runs pickled code, even for a file from elsewhere. Two kinds share the format:
"agent" (online weights + config, the small shipped file) and "training" (everything needed to resume
a run exactly: both networks, optimiser, replay buffer, epsilon, counters, every RNG, metrics).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import torch

from rivernav.errors import RivernavError

FORMAT = "rivernav-dqn"
VERSION = 1


def to_storable(value):
    """NumPy arrays -> tensors, recursively, so the file loads under weights_only=True."""
    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: to_storable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(to_storable(v) for v in value)
    return value


def save(payload: dict, path: str | os.PathLike, kind: str, overwrite: bool = False) -> Path:
    """Write `payload` to `path` via a temporary file and a rename, so a crash never leaves half a file."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise RivernavError(f"{path} exists; pass overwrite=True (--overwrite) to replace it, or choose another path")
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as f:
            torch.save(to_storable({"format": FORMAT, "version": VERSION, "kind": kind, **payload}), f)
        os.chmod(tmp, 0o644)  # mkstemp makes it owner-only; a checkpoint is meant to be shared
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load(path: str | os.PathLike, kinds: tuple[str, ...] = ("agent", "training")) -> dict:
    """Read a checkpoint of one of `kinds`; a missing, truncated, foreign or wrong-kind file raises RivernavError."""
    path = Path(path)
    if not path.is_file():
        raise RivernavError(f"checkpoint {path} does not exist; train one with `python -m rivernav train`")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True, mmap=True)  # tensors read only when used
    except Exception as exc:  # torch raises several types for truncated or foreign files
        raise RivernavError(
            f"checkpoint {path} is corrupt or not a rivernav DQN checkpoint ({type(exc).__name__}: {exc}); "
            "delete it and train again"
        ) from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise RivernavError(f"{path} is not a rivernav DQN checkpoint (no '{FORMAT}' format tag)")
    if data.get("version") != VERSION:
        raise RivernavError(f"checkpoint {path} has format version {data.get('version')}, expected {VERSION}")
    if data.get("kind") not in kinds:
        raise RivernavError(f"checkpoint {path} is a {data.get('kind')!r} checkpoint; expected one of {kinds}")
    agent = data.get("agent", data)
    if not isinstance(agent, dict):
        raise RivernavError(f"checkpoint {path} has no agent in it; it is incomplete, delete it and train again")
    require(agent, ("config", "obs_dim", "n_actions", "online"), path)
    check_header(agent, path)
    _check_finite(agent["online"], path)
    return data


def _check_finite(weights: dict, path) -> None:
    """Refuse NaN or infinite weights: such a network gives NaN Q-values and argmax then always picks action 0."""
    for name, tensor in weights.items():
        if torch.is_tensor(tensor) and tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise RivernavError(f"checkpoint {path} has NaN or infinite weights in {name!r}, so it cannot act; "
                                "train again, or use the shipped agent (rivernav.study.profiles.shipped_agent_path())")


def check_fits(obs_dim: int, n_actions: int, expected: tuple[int, int], path) -> None:
    """Refuse a network that cannot drive an env whose (observation size, action count) is `expected`."""
    env_obs, env_actions = (int(v) for v in expected)
    if (int(obs_dim), int(n_actions)) != (env_obs, env_actions):
        raise RivernavError(
            f"checkpoint {path} is a network for {obs_dim} observation values and {n_actions} actions, but the "
            f"environment gives {env_obs} values and has {env_actions} actions; use a checkpoint trained on this "
            "environment (python -m rivernav train), or the shipped agent"
        )


def require(data: dict, keys: tuple[str, ...], path) -> None:
    missing = [k for k in keys if k not in data]
    if missing:
        raise RivernavError(f"checkpoint {path} lacks {missing}; it is incomplete, delete it and train again")


# Our choice: 4 GiB, 30 times the paper's replay buffer (20,000 transitions of 36 values, twice, in float32, is
# 6 MB; 1e6 transitions of 500 values is 4 GB): a checkpoint claiming more is refused before the agent is built.
MAX_REPLAY_BYTES = 4 << 30


def parameter_shapes(obs_dim: int, n_actions: int, hidden_sizes) -> dict[str, tuple[int, ...]]:
    """The shapes of a `QNetwork`'s state_dict for these sizes (its Linear layers are `layers.0`, `layers.2`, ...),
    computed without building it."""
    sizes = [obs_dim, *hidden_sizes, n_actions]
    shapes = {}
    for i, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        shapes[f"layers.{2 * i}.weight"], shapes[f"layers.{2 * i}.bias"] = (fan_out, fan_in), (fan_out,)
    return shapes


def check_header(data: dict, path) -> None:
    """Refuse, before anything is allocated, a header whose sizes (obs_dim, n_actions, the config's layers and
    replay capacity) do not match the weights the file holds or would build an outsized agent."""
    from rivernav.dqn.config import DQNConfig

    config = DQNConfig.from_dict(data["config"])
    obs_dim, n_actions = data["obs_dim"], data["n_actions"]
    if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in (obs_dim, n_actions)):
        raise RivernavError(f"checkpoint {path}: obs_dim and n_actions must be whole numbers >= 1, got {obs_dim!r} "
                            f"and {n_actions!r}; the file is corrupt, delete it and train again")
    online = data["online"]
    found = {k: tuple(v.shape) for k, v in online.items() if torch.is_tensor(v)} if isinstance(online, dict) else {}
    expected = parameter_shapes(obs_dim, n_actions, config.hidden_sizes)
    if found != expected:
        raise RivernavError(f"checkpoint {path}: its header (obs_dim={obs_dim}, n_actions={n_actions}, hidden_sizes="
                            f"{config.hidden_sizes}) does not match the weights it holds ({found}); the file is "
                            "corrupt or edited, delete it and train again")
    replay = config.buffer_size * (2 * obs_dim * 4 + 8 + 4 + 2)  # obs and next_obs float32, action, reward, flags
    if replay > MAX_REPLAY_BYTES:
        raise RivernavError(f"checkpoint {path}: its config's replay buffer ({config.buffer_size:,} transitions of "
                            f"{obs_dim} values) would take {replay / 2**30:.1f} GiB, more than the "
                            f"{MAX_REPLAY_BYTES / 2**30:.0f} GiB rivernav allows (checkpoint.MAX_REPLAY_BYTES)")
