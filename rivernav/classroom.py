"""The class profile's shipped results: what a notebook computed once, read back in a live class.

A class on a shared hub cannot wait for every plan, episode and animation while other users' kernels take
the cores. A notebook cell that is slow but deterministic (its budgets count work, its randomness is seeded)
wraps its work in `cached(name, key, mode, compute)`:

- mode "off" (every notebook's default): compute, as if this module did not exist;
- mode "use" (the class profile, notebooks/profiles/class/): read `data/class/<name>.pkl` when its stored
  key equals `key` (the parameters that decide the result), else compute live and say why;
- mode "build" (`make class`): compute, and write the result with its provenance (the command that made it,
  the kit's commit, the UTC time, the seconds it took) into data/class/, the provenance also into
  data/class/MANIFEST.json so a reader sees where every shipped number comes from.

Nothing here is typed by hand: every stored value is what `compute` returned when `make class` ran, and
tests/test_classroom.py recomputes a shipped entry and compares it with the stored one.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from rivernav import atomic
from rivernav.errors import RivernavError
from rivernav.resources import kit_root

T = TypeVar("T")
MODES = ("off", "use", "build")
CACHE_DIR = kit_root() / "data" / "class"
MANIFEST = "MANIFEST.json"
BUILD_COMMAND = "make class"  # what writes data/class/ (the Makefile runs the notebooks with cache="build")


def _path(name: str, folder: Path) -> Path:
    if not name or any(part in ("", ".", "..") for part in name.split("/")):
        raise RivernavError(f"a cached result's name is a relative path such as '00_quickstart/plan', got {name!r}")
    return folder / f"{name}.pkl"


def _canonical(key: dict) -> str:
    """The key as text, so keys compare by value (tuples and lists alike, dict order ignored)."""
    try:
        return json.dumps(key, sort_keys=True, default=repr)
    except TypeError as err:
        raise RivernavError(f"a cached result's key must be a dict of plain values (numbers, strings, lists), "
                            f"got {key!r}: {err}") from None


def _commit() -> str:
    """The checkout's short commit ("" outside a git checkout)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=kit_root(), capture_output=True,
                              text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _kit() -> str:
    """The hash of the kit's sources and maps (the sweep engine's), so a reader sees when a result predates them."""
    from rivernav.sweeps.engine import kit_version

    return kit_version()


def read(name: str, key: dict, folder: Path | None = None):
    """(value, provenance) stored under `name` for `key`, or (None, why not) when there is none for that key."""
    path = _path(name, folder or CACHE_DIR)
    if not path.is_file():
        return None, f"no shipped result {path.name} (run `{BUILD_COMMAND}`)"
    with path.open("rb") as fh:
        stored = pickle.load(fh)  # the kit's own file, written by write() below
    if _canonical(stored["key"]) != _canonical(key):
        return None, (f"the shipped {name} was made for {stored['key']}, not {key} (run `{BUILD_COMMAND}` "
                      f"after changing the class profile)")
    return stored["value"], stored["provenance"]


def write(name: str, key: dict, value, seconds: float, folder: Path | None = None) -> Path:
    """Store `value` for `key` under `name`, with its provenance, and list it in the folder's manifest."""
    folder = folder or CACHE_DIR
    path = _path(name, folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    provenance = {"command": BUILD_COMMAND, "commit": _commit(), "made_utc": time.strftime("%Y-%m-%d %H:%M UTC",
                  time.gmtime()), "seconds": round(seconds, 2), "python": sys.version.split()[0], "kit": _kit()}
    atomic.write_bytes(path, pickle.dumps({"key": key, "value": value, "provenance": provenance}))
    manifest_path = folder / MANIFEST
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    manifest[name] = {"key": json.loads(_canonical(key)), **provenance}
    atomic.write_text(manifest_path, json.dumps(dict(sorted(manifest.items())), indent=1) + "\n")
    return path


def cached(name: str, key: dict, mode: str, compute: Callable[[], T], folder: Path | None = None) -> T:
    """`compute()`, or its shipped result (mode "use"), or `compute()` stored for the class (mode "build")."""
    if mode not in MODES:
        raise RivernavError(f"cache mode must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "use":
        value, provenance = read(name, key, folder)
        if value is not None:
            print(f"[class] shipped result {name}: made by `{provenance['command']}` at {provenance['commit'] or '?'}, "
                  f"{provenance['made_utc']} ({provenance['seconds']:g} s to compute)")
            if provenance.get("kit") != _kit():
                print(f"[class] note: the kit's code or maps changed since; `{BUILD_COMMAND}` makes it again")
            return value
        print(f"[class] computing {name} live: {provenance}")
    started = time.perf_counter()
    value = compute()
    if mode == "build":
        write(name, key, value, time.perf_counter() - started, folder)
    return value


def main(argv=None) -> int:
    """`python -m rivernav.classroom [MAP ...]`: store the river current of every bundled and unseen map (or of
    the maps named), so the class's kernels read it instead of solving it (`rivernav.flow_store`)."""
    from rivernav.flow import store_currents
    from rivernav.maps import bundled_map_names, unseen_map_names

    names = list(argv if argv is not None else sys.argv[1:])
    for stored in store_currents(names or [*bundled_map_names(), *unseen_map_names()]):
        print(f"stored {stored}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
