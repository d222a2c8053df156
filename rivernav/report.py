"""Where notebooks put their figures and tables: `build/report/` under `make reproduce`, nowhere in tests.

Each notebook has a `report_dir` parameter; empty (the fast default) means "show, don't save".
"""

from __future__ import annotations

from pathlib import Path


def _target(report_dir: str | Path | None, name: str) -> Path | None:
    if not report_dir:
        return None
    path = Path(report_dir) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig, name: str, report_dir: str | Path | None, dpi: int = 120) -> Path | None:
    """Write `fig` as `<report_dir>/<name>.png` when a report directory is set."""
    path = _target(report_dir, f"{name}.png")
    if path is not None:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def save_table(table, name: str, report_dir: str | Path | None) -> Path | None:
    """Write a pandas DataFrame as `<name>.csv` and `<name>.md` when a report directory is set."""
    path = _target(report_dir, f"{name}.csv")
    if path is not None:
        table.to_csv(path, index=False)
        path.with_suffix(".md").write_text(_markdown(table) + "\n")
    return path


def _markdown(table) -> str:
    """A GitHub-style Markdown table without the optional `tabulate` dependency."""
    cols = [str(c) for c in table.columns]
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    rows = [" | ".join(fmt(v) for v in row) for row in table.itertuples(index=False)]
    return "\n".join(["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + [f"| {r} |" for r in rows])
