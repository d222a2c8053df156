"""First routes pinned bit for bit: BIT* and MEO-BIT* on the three bundled waterway maps, a few seeds each, against
values computed with the code at c634215 (before the first route's fixed costs were cut). A change that speeds up
the planner must not move a route: the shipped sweeps and notebooks depend on them."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from rivernav import load_map
from rivernav.planning import BITStar, Budget, PlanningProblem
from rivernav.planning.meo_bitstar import MEOBITStar

# (map, planner, seed): (batches to the first route, samples, edges checked, edges popped per batch, cost as
# float.hex(), the first 16 hex digits of sha256 of the path's float64 bytes)
PINNED = {
    ("achao", "BIT*", 0): (1, 200, 47, [213], "0x1.3462a5ffd9db0p+14", "cf216dea8032229f"),
    ("achao", "BIT*", 4): (1, 200, 43, [216], "0x1.2abb12ee5b241p+14", "1cf62aab77e7b3c9"),
    ("achao", "BIT*", 9): (1, 200, 47, [119], "0x1.2dbb940ac21bdp+14", "822c5e1f3bb990fb"),
    ("achao", "MEO-BIT*", 1): (1, 200, 41, [221], "0x1.2eafb5c614256p+14", "e7372bd5fc104643"),
    ("chonchi", "BIT*", 0): (1, 200, 16, [26], "0x1.1b4d1596293dfp+13", "d6f7110f35d9f8ab"),
    ("chonchi", "BIT*", 4): (1, 200, 31, [82], "0x1.389d2053b3c23p+13", "6436fbb25b5fe427"),
    ("chonchi", "BIT*", 9): (1, 200, 22, [55], "0x1.202b3e8ea611fp+13", "597ac09a8003ecf9"),
    ("chonchi", "MEO-BIT*", 1): (1, 200, 14, [15], "0x1.1ed312b7c243cp+13", "9802abe878d1f50b"),
    ("calbuco", "BIT*", 0): (2, 400, 1011, [2023, 1405], "0x1.77da18546a1e5p+14", "8282803b52376446"),
    ("calbuco", "BIT*", 4): (1, 200, 298, [977], "0x1.7797b89659950p+14", "722b76612b592e35"),
    ("calbuco", "BIT*", 9): (2, 400, 817, [2010, 1415], "0x1.6c21000f12754p+14", "4a994f53aa4e739e"),
    ("calbuco", "MEO-BIT*", 1): (6, 1200, 3111, [1982, 2759, 3042, 3027, 2910, 1346], "0x1.55032311f340fp+14",
                                 "7258287029b7ec62"),
}


@pytest.fixture(scope="module")
def problems():
    out = {}
    for name in {key[0] for key in PINNED}:
        grid = load_map(name)
        out[name] = PlanningProblem(grid, grid.default_start, grid.default_goal)
    return out


@pytest.mark.parametrize("key", sorted(PINNED), ids=lambda key: f"{key[0]}-{key[1]}-{key[2]}")
def test_first_route_is_bit_for_bit_the_pinned_one(problems, key, monkeypatch):
    name, kind, seed = key
    popped = []
    close = BITStar._close_batch

    def counted(self, search, batch):
        popped.append(int(batch.queues.popped))
        return close(self, search, batch)

    monkeypatch.setattr(BITStar, "_close_batch", counted)
    planner = BITStar(seed=seed) if kind == "BIT*" else MEOBITStar(seed=seed, workers=2)
    result = planner.plan(problems[name], Budget(batches=1))
    while not result.solved:
        result = planner.plan(problems[name], Budget(batches=1))
    digest = hashlib.sha256(np.ascontiguousarray(result.path, dtype=np.float64).tobytes()).hexdigest()[:16]
    assert (result.batches, result.samples, result.edges_checked, popped, result.cost.hex(), digest) == PINNED[key]
