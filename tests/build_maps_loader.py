"""`scripts/build_maps.py` loaded as a module, for the tests that read its scenes."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build_maps_module():
    spec = importlib.util.spec_from_file_location("build_maps", ROOT / "scripts" / "build_maps.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["build_maps"] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module
