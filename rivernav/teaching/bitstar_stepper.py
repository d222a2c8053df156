"""BIT* batch by batch, for notebook 03's stepper: record one run's batches, then draw any one of them.

`BatchStepper.record(problem, batches)` runs a planner (the readable `ReferenceBITStar` by default) with an
observer and keeps, after every batch, its `BatchSnapshot` (samples, tree, best cost, the best edges queued
when the batch's search began) and the best path. `draw(fig, batch)` draws one batch: the informed set the
batch sampled from, the samples, the tree, the queue's best edges and the best path; `widget()` puts a
slider over the batches above an image of the chosen one.

The informed set drawn is exact for a cost whose lower bound is a constant lambda per metre of straight line
(length: lambda = 1; energy: lambda = P(V) / (V + max current)): {x : lambda (|x - s| + |x - g|) < c_best},
the ellipse with foci s and g whose focal sum is c_best / lambda.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from matplotlib.collections import LineCollection

from rivernav.errors import RivernavError
from rivernav.planning import BatchSnapshot, Budget, PlanningProblem, ReferenceBITStar
from rivernav.plotting import draw_map, draw_path
from rivernav.teaching.hybrid_current_route import informed_ellipse


def lower_bound_per_metre(cost) -> float | None:
    """lambda of a cost whose lower bound is lambda x straight-line length (None when it is not of that form)."""
    return getattr(cost, "lower_bound_per_metre", None)


def informed_area(start, goal, c_best: float, per_metre: float) -> float:
    """Area (m^2) of the ellipse {x : per_metre (|x - start| + |x - goal|) < c_best}: pi a b (inf: no solution)."""
    if not np.isfinite(c_best):
        return np.inf
    focal, d = c_best / per_metre, float(np.hypot(*np.subtract(goal, start)))
    return float(np.pi * focal / 2 * np.sqrt(max(focal**2 - d**2, 0.0)) / 2)


@dataclass
class BatchStepper:
    """One recorded run, batch by batch: `snapshots[i]` and `best_paths[i]` are the state after batch i."""

    problem: PlanningProblem
    snapshots: list[BatchSnapshot]
    best_paths: list[np.ndarray]
    planner: str = "BIT* (reference)"
    per_metre: float | None = field(init=False)
    _focal_sums: np.ndarray | None = field(init=False, default=None, repr=False)  # lb(s, x) + lb(x, g), free cells
    _live: dict = field(init=False, default_factory=dict, repr=False)  # (figsize, dpi) -> LiveBatches

    def __post_init__(self):
        self.per_metre = lower_bound_per_metre(self.problem.cost)

    @classmethod
    def record(cls, problem: PlanningProblem, batches: int, seed: int = 0, batch_size: int = 100,
               planner_class=ReferenceBITStar) -> BatchStepper:
        """Run `batches` batches of `planner_class(seed, batch_size=...)` on `problem`, keeping every batch."""
        snapshots, paths = [], []
        planner = planner_class(seed=seed, batch_size=batch_size)
        planner.observer = lambda snap: (snapshots.append(snap), paths.append(planner.best_path.copy()))
        planner.plan(problem, Budget(batches=batches))
        if not snapshots:
            raise RivernavError(f"{planner.name} recorded no batch on this problem (start equal to goal, or "
                                "unreachable?): choose a start and goal in the same water")
        return cls(problem, snapshots, paths, planner.name)

    def __len__(self) -> int:
        return len(self.snapshots)

    def snapshot(self, batch: int) -> BatchSnapshot:
        if not 0 <= batch < len(self):
            raise RivernavError(f"batch must be 0..{len(self) - 1} (the recorded batches), got {batch}")
        return self.snapshots[batch]

    def informed_fraction(self, batch: int) -> float:
        """Share of the free water inside the informed set batch `batch` sampled from (1: no solution yet).

        Counted over the free cells' centres with the cost's own lower bound, so it is right for any cost."""
        c_best = self.snapshot(batch).c_best_at_start
        if not np.isfinite(c_best):
            return 1.0
        if self._focal_sums is None:
            grid, problem = self.problem.grid, self.problem
            rows, cols = np.divmod(grid.free_cells(problem.clearance), grid.shape[1])
            centres = grid.cell_to_world(np.column_stack((rows, cols)))
            n = len(centres)
            self._focal_sums = (problem.cost.lower_bound(np.repeat([problem.start], n, 0), centres)
                                + problem.cost.lower_bound(centres, np.repeat([problem.goal], n, 0)))
        return float(np.mean(self._focal_sums < c_best))

    def rows(self) -> list[dict]:
        """One row per batch: the informed set it sampled, what it drew and searched, the best cost after."""
        return [{"batch": i + 1, "sampled below cost": s.c_best_at_start,
                 "informed share of water": self.informed_fraction(i), "new samples": len(s.new_samples),
                 "edges popped": s.edges_popped, "queue peak": s.queue_peak,
                 "tree edges": len(s.tree_edges), "best cost after": s.c_best} for i, s in enumerate(self.snapshots)]

    def shrink_batch(self) -> int | None:
        """The first batch whose informed set is smaller than its predecessor's, if any (None: it never shrinks)."""
        fractions = [self.informed_fraction(i) for i in range(len(self))]
        return next((i for i in range(1, len(self)) if fractions[i] < fractions[i - 1] * 0.999), None)

    def draw(self, fig, batch: int, queue_edges: int = 60, km: bool = True, legend: bool = True) -> dict:
        """Draw batch `batch` (0-based) on `fig`; returns what was drawn (counts, for tests and captions)."""
        snap, scale = self.snapshot(batch), 1e-3 if km else 1.0
        fig.clear()
        ax = fig.add_subplot(1, 1, 1)
        draw_map(ax, self.problem.grid, endpoints=False, km=km)
        old = snap.samples[~_rows_in(snap.samples, snap.new_samples)] if len(snap.new_samples) else snap.samples
        ax.plot(*(old.T * scale), ".", ms=1.5, color="#9a9a9a", label="older samples")
        ax.plot(*(snap.new_samples.T * scale), ".", ms=2.5, color="#222222", label="this batch's samples")
        ax.add_collection(LineCollection(snap.tree_edges * scale, colors="#1f77b4", lw=0.6, label="tree"))
        queued = snap.queued_edges[:queue_edges]
        if len(queued):
            ax.add_collection(LineCollection(queued * scale, colors="#ff7f0e", lw=1.4, label="best queued edges"))
        outline = self._outline(snap.c_best_at_start)
        before = self._outline(self.snapshots[batch - 1].c_best_at_start) if batch > 0 else None
        if before is not None and snap.c_best_at_start < self.snapshots[batch - 1].c_best_at_start:
            ax.plot(*(before.T * scale), ":", color="#777777", lw=1.0, label="previous batch's informed set")
        if outline is not None:
            ax.plot(*(outline.T * scale), "k--", lw=1.2, label="informed set sampled")
        path = self.best_paths[batch]
        if len(path):
            draw_path(ax, path, km=km, color="#d62728", lw=1.8, label="best path")
        ax.plot(*(snap.foci[0] * scale), "o", color="#2ca02c", ms=7, zorder=5)
        ax.plot(*(snap.foci[1] * scale), "*", color="#d62728", ms=12, zorder=5)
        best = f"best {snap.c_best:,.0f}" if np.isfinite(snap.c_best) else "no solution yet"
        share = self.informed_fraction(batch)
        ax.set_title(f"{self.planner}, batch {batch + 1}/{len(self)}: {best}\nsampled from {100 * share:.0f} % of "
                     "the water", fontsize=9)
        left, right, bottom, top = self.problem.grid.extent
        ax.set(xlim=(left * scale, right * scale), ylim=(bottom * scale, top * scale))
        if legend:
            ax.legend(loc="lower left", fontsize=6, markerscale=3, framealpha=0.8)
        return {"samples": len(snap.samples), "new": len(snap.new_samples), "tree": len(snap.tree_edges),
                "queued": len(queued), "ellipse": outline is not None, "path": len(path)}

    def _outline(self, c_best: float) -> np.ndarray | None:
        if self.per_metre is None or not np.isfinite(c_best):
            return None
        start, goal = self.snapshots[0].foci
        straight = float(np.hypot(*(goal - start)))
        return informed_ellipse(start, goal, max(c_best / self.per_metre, straight * (1 + 1e-9)))

    def png(self, batch: int, figsize=(7.5, 6.0), dpi: int = 90) -> bytes:
        """Batch `batch` drawn as PNG bytes, in place on one live figure per size (`LiveBatches`), then cached."""
        key = (tuple(figsize), int(dpi))
        if key not in self._live:
            self._live[key] = LiveBatches(self, figsize, dpi)
        return self._live[key].png(batch)

    def widget(self, figsize=(7.5, 6.0)):
        """A slider over the recorded batches above the chosen batch's picture. Every batch is drawn now and the
        browser switches between them (`rivernav.teaching.live_frames.stacked_widget`): a move needs no kernel.

        Returns the (slider, box) pair, the box displayed; the slider's value is the 0-based batch."""
        import ipywidgets as widgets
        from IPython.display import display

        from rivernav.teaching.live_frames import stacked_widget

        slider = widgets.SelectionSlider(options=[(str(i + 1), i) for i in range(len(self))], value=0,
                                         description="batch")
        box = stacked_widget([self.png(i, figsize) for i in range(len(self))], [slider])
        display(box)
        return slider, box


class LiveBatches:
    """`BatchStepper.draw` for the slider, redrawn in place: the map, the endpoints and the axes drawn once;
    the samples, tree, queue, informed sets, best path, legend and title set per batch; each batch's frame kept."""

    def __init__(self, stepper: BatchStepper, figsize=(7.5, 6.0), dpi: int = 90, queue_edges: int = 60):
        from rivernav.teaching.live_frames import FrameCache, LiveFrame

        self.stepper, self.queue_edges, scale = stepper, queue_edges, 1e-3
        self.live = LiveFrame(figsize, dpi)
        ax = self.live.figure.add_subplot(1, 1, 1)
        draw_map(ax, stepper.problem.grid, endpoints=False, km=True)
        self.old, = ax.plot([], [], ".", ms=1.5, color="#9a9a9a", label="older samples")
        self.new, = ax.plot([], [], ".", ms=2.5, color="#222222", label="this batch's samples")
        self.tree = ax.add_collection(LineCollection([], colors="#1f77b4", lw=0.6, label="tree"))
        self.queued = ax.add_collection(LineCollection([], colors="#ff7f0e", lw=1.4, label="best queued edges"))
        self.before, = ax.plot([], [], ":", color="#777777", lw=1.0, label="previous batch's informed set")
        self.outline, = ax.plot([], [], "k--", lw=1.2, label="informed set sampled")
        self.path, = ax.plot([], [], color="#d62728", lw=1.8, label="best path")
        start, goal = stepper.snapshots[0].foci
        ax.plot(*(start * scale), "o", color="#2ca02c", ms=7, zorder=5)
        ax.plot(*(goal * scale), "*", color="#d62728", ms=12, zorder=5)
        left, right, bottom, top = stepper.problem.grid.extent
        ax.set(xlim=(left * scale, right * scale), ylim=(bottom * scale, top * scale))
        ax.set_title(f"{stepper.planner}, batch 1/{len(stepper)}: no solution yet\nsampled from 100 % of the water",
                     fontsize=9)
        legend = ax.legend(loc="lower left", fontsize=6, markerscale=3, framealpha=0.8)
        self.title = ax.title
        self.live.moving(self.old, self.new, self.tree, self.queued, self.before, self.outline, self.path,
                         self.title, legend)
        self.frames = FrameCache(self._draw)

    def update(self, batch: int) -> None:
        """Set every moving artist to batch `batch` (0-based), as `BatchStepper.draw` draws it."""
        stepper, scale = self.stepper, 1e-3
        snap = stepper.snapshot(batch)
        old = snap.samples[~_rows_in(snap.samples, snap.new_samples)] if len(snap.new_samples) else snap.samples
        self.old.set_data(*(old.reshape(-1, 2).T * scale))
        self.new.set_data(*(snap.new_samples.reshape(-1, 2).T * scale))
        self.tree.set_segments(snap.tree_edges * scale)
        self.queued.set_segments(snap.queued_edges[:self.queue_edges] * scale)
        outline = stepper._outline(snap.c_best_at_start)
        before = stepper._outline(stepper.snapshots[batch - 1].c_best_at_start) if batch > 0 else None
        shrunk = before is not None and snap.c_best_at_start < stepper.snapshots[batch - 1].c_best_at_start
        for line, points in ((self.outline, outline), (self.before, before if shrunk else None)):
            line.set_visible(points is not None)
            if points is not None:
                line.set_data(*(points.T * scale))
        path = stepper.best_paths[batch]
        self.path.set_data(*(np.asarray(path, float).reshape(-1, 2).T * scale))
        best = f"best {snap.c_best:,.0f}" if np.isfinite(snap.c_best) else "no solution yet"
        share = stepper.informed_fraction(batch)
        self.title.set_text(f"{stepper.planner}, batch {batch + 1}/{len(stepper)}: {best}\nsampled from "
                            f"{100 * share:.0f} % of the water")

    def _draw(self, batch: int) -> bytes:
        self.update(batch)
        return self.live.png()

    def png(self, batch: int) -> bytes:
        self.stepper.snapshot(batch)  # a batch out of range is refused before any drawing
        return self.frames(int(batch))


def _rows_in(points: np.ndarray, subset: np.ndarray) -> np.ndarray:
    """For each row of points, whether it is one of subset's rows (exact equality: the same drawn samples)."""
    seen = {tuple(p) for p in subset.tolist()}
    return np.array([tuple(p) in seen for p in points.tolist()], dtype=bool)
