"""The package installed from a wheel, not from the checkout, finds its data and runs notebook 00.

The wheel is built from a copy of the package's sources (so the checkout gets no build/ or egg-info) and
installed into a fresh venv without system site-packages. The venv reuses the shared venv's pinned packages
through a `.pth` file that names the shared site-packages folder: a folder named in a `.pth` file is put on
`sys.path`, but the `.pth` files inside it, among them the finder of the checkout's editable install, are not
run, so the checkout's `rivernav` is not importable there. Everything runs from a folder outside the checkout,
with no PYTHONPATH.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from rivernav import resources

CHECKOUT = Path(__file__).resolve().parents[1]
BUILD_INPUTS = ("rivernav", "pyproject.toml", "setup.py", "MANIFEST.in", "README.md", *resources.KIT_TREES)
QUICKSTART = CHECKOUT / "notebooks" / "00_quickstart.ipynb"
SKIPPED = {"__pycache__", "_data", "rivernav.egg-info", ".ipynb_checkpoints"}  # never built into the wheel
INSTALLED_STAMP = "installed"
SEPARATOR = "----- notebook 00 -----"
STEP_TIMEOUT_S = 300  # our choice: a stalled build or run fails the test instead of hanging `make test`

# What the installed package reports about itself: where it is imported from and where it finds its files.
PROBE = """
import hashlib, json
import rivernav
from rivernav import resources
from rivernav.dqn.seed_runs import load_seed_runs
from rivernav.encounters.sets import load_set
from rivernav.study.profiles import PROFILES, shipped_agent_path
from rivernav.study.shipped import shipped_paths

files = sorted(p for p in resources.data_path().rglob("*") if p.is_file())
files += sorted(p for p in resources.notebook_profiles_path().rglob("*") if p.is_file())
print(json.dumps({
    "package": rivernav.__file__,
    "checkout": None if resources.checkout_root() is None else str(resources.checkout_root()),
    "kit_root": str(resources.kit_root()),
    "files": {str(p.relative_to(resources.kit_root())): hashlib.sha256(p.read_bytes()).hexdigest() for p in files},
    "agent": str(shipped_agent_path()),
    "claims_table": str(shipped_paths("claims")[0]),
    "notebook_parameters": PROFILES["paper"].notebook_parameters("00_quickstart"),
    "seed_runs": len(load_seed_runs().summaries),
    "encounters": len(load_set("tuning")),
}))
"""


def _run(command: list, cwd: Path, env: dict | None = None) -> str:
    done = subprocess.run([str(part) for part in command], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=STEP_TIMEOUT_S)
    assert done.returncode == 0, f"{command} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


def _kit_files() -> dict[str, str]:
    root = resources.checkout_root()
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for tree in resources.KIT_TREES for p in sorted((root / tree).rglob("*"))
            if p.is_file() and not any(part.startswith((".", "__pycache__")) for part in p.relative_to(root).parts)}


def _input_files() -> list[Path]:
    found = [CHECKOUT / "environment.txt"]
    for name in BUILD_INPUTS:
        path = CHECKOUT / name
        found += sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    return [p for p in found if not any(part in SKIPPED for part in p.relative_to(CHECKOUT).parts)]


def _inputs_digest() -> str:
    """Of everything the installed venv depends on: the build inputs, environment.txt and this interpreter."""
    digest = hashlib.sha256(sys.executable.encode())
    for path in _input_files():
        digest.update(str(path.relative_to(CHECKOUT)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _install(folder: Path) -> Path:
    """Build the wheel from a copy of the sources and install it into a fresh venv in `folder`; its python."""
    sources = folder / "src"
    for path in _input_files()[1:]:
        (sources / path.relative_to(CHECKOUT)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, sources / path.relative_to(CHECKOUT))
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
          "-w", folder / "dist", sources], cwd=folder)
    (wheel,) = (folder / "dist").glob("rivernav-*.whl")
    venv = folder / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=folder)
    python = venv / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=folder).strip())
    (site / "shared_venv.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # --target: pip of the shared venv writes into the fresh venv only (it implies --ignore-installed, so the
    # checkout's editable install is neither seen nor touched).
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", "--target", site, wheel],
         cwd=folder)
    return python


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """The fresh venv's python and site-packages, and what the installed package printed when run from a
    folder outside the checkout: the probe's JSON and notebook 00's output.

    The venv is kept in build/test-wheel/<digest of its inputs>/ and made again when any input changes, so a
    second `make test` of the same sources reuses the wheel and the numba kernels compiled in the venv."""
    if resources.checkout_root() is None:
        pytest.skip("builds the wheel from the kit's checkout; this rivernav is installed from a wheel")
    cache = resources.output_root() / "build" / "test-wheel"
    folder = cache / _inputs_digest()
    if not (folder / INSTALLED_STAMP).is_file():
        shutil.rmtree(cache, ignore_errors=True)  # one venv at a time: an older digest is stale
        folder.mkdir(parents=True)
        _install(folder)
        (folder / INSTALLED_STAMP).write_text("")
    python = folder / "venv" / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=folder).strip())
    work = tmp_path_factory.mktemp("elsewhere")
    cells = [cell["source"] for cell in json.loads(QUICKSTART.read_text())["cells"] if cell["cell_type"] == "code"]
    quickstart = "\n\n".join("".join(source) if isinstance(source, list) else source for source in cells)
    (work / "run.py").write_text(f"{PROBE}\nprint({SEPARATOR!r})\n{quickstart}\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", resources.DATA_ENV)}
    env |= {"MPLBACKEND": "Agg", "PYTHONHASHSEED": "0"}
    probe, printed = _run([python, work / "run.py"], cwd=work, env=env).split(SEPARATOR + "\n")
    return {"site": site, "probe": json.loads(probe), "quickstart": printed}


def test_the_installed_package_finds_every_data_file_inside_itself(installed):
    probe = installed["probe"]
    shipped = installed["site"] / resources.PACKAGE / resources.SHIPPED_DIR
    assert Path(probe["package"]).parent == installed["site"] / resources.PACKAGE
    assert probe["checkout"] is None
    assert Path(probe["kit_root"]) == shipped
    assert probe["files"] == _kit_files()  # every shipped file, byte for byte, and nothing else
    assert Path(probe["agent"]) == shipped / "data" / "checkpoints" / "dqn_achao.pt"
    assert Path(probe["claims_table"]) == shipped / "data" / "sweeps" / "claims.csv"
    assert probe["notebook_parameters"] == json.loads(
        (CHECKOUT / "notebooks" / "profiles" / "paper" / "00_quickstart.json").read_text())
    assert probe["seed_runs"] > 0 and probe["encounters"] > 0


def test_the_installed_package_runs_the_quickstart_notebook_outside_the_checkout(installed):
    printed = installed["quickstart"]
    assert "solved after" in printed and " MJ of propulsion energy upstream" in printed, printed
    route = next(line for line in printed.splitlines() if line.startswith("route: "))
    assert route == _checkout_route(), "the installed package plans another route than the checkout"


def _checkout_route() -> str:
    """Notebook 00's route line, planned here by the checkout's package with the notebook's default parameters."""
    from rivernav import load_map
    from rivernav.energy import EnergyCost
    from rivernav.flow import FlowField
    from rivernav.planning import Budget, MEOBITStar, PlanningProblem

    grid = load_map("achao")
    energy = EnergyCost(FlowField.from_map(grid, mean_current=0.5))
    problem = PlanningProblem(grid, grid.default_goal, grid.default_start, cost=energy, clearance=50.0)
    result = MEOBITStar(seed=0).plan(problem, Budget(batches=20, seconds=60.0))
    return f"route: {result.length / 1000:.2f} km, {result.energy / 1e6:.1f} MJ of propulsion energy upstream"


def test_setup_py_ships_the_trees_the_package_looks_in():
    tree = ast.parse((CHECKOUT / "setup.py").read_text())
    assigned = {node.targets[0].id: ast.literal_eval(node.value) for node in tree.body
                if isinstance(node, ast.Assign) and node.targets[0].id == "KIT_TREES"}
    assert assigned == {"KIT_TREES": resources.KIT_TREES}


def test_in_a_checkout_every_path_is_the_checkouts_own():
    root = resources.checkout_root()
    assert root == CHECKOUT
    assert resources.kit_root() == CHECKOUT
    assert resources.data_path("maps", "achao.npz") == CHECKOUT / "data" / "maps" / "achao.npz"
    assert resources.notebook_profiles_path("paper") == CHECKOUT / "notebooks" / "profiles" / "paper"
    assert resources.output_root() == CHECKOUT


def test_in_a_checkout_runs_write_where_they_did():
    from rivernav.study.profiles import ROOT, shipped_agent_path
    from rivernav.study.training_run import training_outputs

    assert ROOT == CHECKOUT
    assert shipped_agent_path() == CHECKOUT / "data" / "checkpoints" / "dqn_achao.pt"
    assert training_outputs("paper")["agent"] == CHECKOUT / "data" / "checkpoints" / "dqn_achao.pt"
    assert training_outputs("quick")["full"] == CHECKOUT / "build" / "checkpoints" / "dqn_quick.full.pt"


def test_rivernav_data_names_another_data_folder(monkeypatch, tmp_path):
    monkeypatch.setenv(resources.DATA_ENV, str(tmp_path))
    assert resources.data_path("maps") == tmp_path / "maps"
