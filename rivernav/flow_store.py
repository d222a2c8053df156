"""River currents solved once and read back: the potential-flow solve of `rivernav.flow`, kept on disk.

Building a map's current solves a sparse linear system over every water cell (about 2 s of CPU for the
800 x 800 Achao map), and every notebook, episode runner and sweep worker that makes a `RiverEnv` or an
`EnergyCost` solves it again in its own process. `make class` writes the solve of every bundled map at its
default start and goal here (`python -m rivernav.classroom`, `rivernav.flow.store_currents`), so a class's
kernels read it instead:

- a stored field is read only when its key matches exactly: the map's occupancy (SHA-256) and resolution,
  the two endpoints, the `FlowConfig`, the source of `rivernav/flow.py` (a changed solver is another key)
  and the numpy and scipy versions (another build could round differently);
- what is read is the array the solve returned, bit for bit (`.npy`), so every result is the same as with
  the solve done live;
- nothing is written unless asked (`save`), and with no store every current is solved as before.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import scipy

from rivernav import atomic
from rivernav.maps import grid_sha256
from rivernav.resources import output_root

STORE = output_root() / "build" / "flow_store"  # written by `make class`; not shipped (5 MB per large map)


def key_text(grid, upstream, downstream, config) -> str:
    """Everything that decides the solve's result, as canonical text."""
    solver = Path(__file__).with_name("flow.py").read_bytes()
    return json.dumps({"occupancy_sha256": grid_sha256(grid.occupancy), "resolution_m": float(grid.resolution),
                       "upstream": list(map(float, upstream)), "downstream": list(map(float, downstream)),
                       "config": asdict(config), "solver_sha256": hashlib.sha256(solver).hexdigest(),
                       "numpy": np.__version__, "scipy": scipy.__version__}, sort_keys=True)


def _paths(key: str, folder: Path) -> tuple[Path, Path]:
    stem = hashlib.sha256(key.encode()).hexdigest()[:20]
    return folder / f"{stem}.json", folder / f"{stem}.npy"


def load(grid, upstream, downstream, config, folder: Path | None = None):
    """The stored (u, v) unit field for this solve, or None when there is none for exactly this key."""
    key = key_text(grid, upstream, downstream, config)
    meta, data = _paths(key, folder or STORE)
    if not (meta.is_file() and data.is_file()) or json.loads(meta.read_text()).get("key") != key:
        return None
    u, v = np.load(data, allow_pickle=False)
    return u, v


def save(grid, upstream, downstream, config, field, folder: Path | None = None) -> Path:
    """Store the solve's (u, v) unit field under its key."""
    key = key_text(grid, upstream, downstream, config)
    meta, data = _paths(key, folder or STORE)
    data.parent.mkdir(parents=True, exist_ok=True)
    tmp = data.with_suffix(".tmp.npy")
    np.save(tmp, np.stack(field), allow_pickle=False)
    tmp.replace(data)
    atomic.write_text(meta, json.dumps({"map": grid.name, "key": key}, indent=1) + "\n")
    return data
