"""An episode as an animated GIF that shows everywhere a notebook is read.

`episode_gif` draws the map, the route and the legend once and then only the moving parts per frame (Agg
blitting), so a 30-frame animation of a long voyage takes well under a second instead of redrawing the map
every frame as `matplotlib.animation` does. `gif_html` wraps the bytes in an `<img>` with a data URI: a
`text/html` output that JupyterLab shows as it runs, that the executed notebook keeps, and that the course
book (MyST-NB renders HTML outputs) shows offline.
"""

from __future__ import annotations

import base64
import io

import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from rivernav.errors import RivernavError
from rivernav.plotting import ROUTE_COLOURS, draw_map, draw_path, zoom_to

GIF_DPI = 80  # our choice: 480 px wide from a 6-inch figure, readable, about 200 KB for 30 frames
GIF_FRAMES = 30  # our choice: one frame per ~50 steps of a 1,500-step voyage, smooth enough to follow
FRAME_MS = 120  # display time of a frame; the last one is held GIF_HOLD times as long
GIF_HOLD = 12


def frame_steps(n_steps: int, frames: int) -> np.ndarray:
    """The steps drawn: `frames` steps spread evenly from the first to the last (each once)."""
    if frames < 1:
        raise RivernavError(f"an animation needs at least one frame, got frames={frames!r}")
    return np.unique(np.linspace(0, max(n_steps - 1, 0), frames).round().astype(int))


def episode_gif(grid, record, frames: int = GIF_FRAMES, dpi: int = GIF_DPI, margin: float = 600.0,
                title: str = "") -> bytes:
    """The episode's track growing while the traffic moves, as GIF bytes (start, goal, route drawn once)."""
    fig, ax = plt.subplots(figsize=(6, 6), dpi=dpi)
    draw_map(ax, grid, endpoints=False)
    route, track_m = np.asarray(record.planned_path), np.asarray(record.trajectory)
    draw_path(ax, route, color=ROUTE_COLOURS["energy"], ls="--", lw=1.2, label="planned route")
    ax.plot(*(track_m[0] / 1000), "o", color="#2ca02c", mec="k", ms=8, label="start", zorder=5)
    ax.plot(*(route[-1] / 1000), "*", color="#d62728", ms=13, label="goal", zorder=5)
    zoom_to(ax, np.vstack((track_m, route)), margin)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    fig.set_size_inches(6, float(np.clip(5.4 * (y1 - y0) / (x1 - x0), 3, 6)) + 0.6)  # the zoom's shape, no white band
    (track,) = ax.plot([], [], color=ROUTE_COLOURS["trajectory"], lw=2, label="vessel (hybrid)", animated=True)
    (boats,) = ax.plot([], [], "o", color="#ff7f0e", ms=5, label="traffic", animated=True)
    label = ax.text(0.98, 0.97, "", transform=ax.transAxes, va="top", ha="right", fontsize=9, animated=True,
                    bbox={"fc": "white", "alpha": 0.8, "lw": 0})
    ax.legend(loc="lower left", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    images = []
    for step in frame_steps(len(track_m), frames):
        fig.canvas.restore_region(background)
        track.set_data(*(track_m[: step + 1] / 1000).T)
        if record.traffic:
            boats.set_data(*(np.asarray(record.traffic[min(step, len(record.traffic) - 1)]) / 1000).T)
        end = step == len(track_m) - 1
        label.set_text(f"step {step} of {len(track_m) - 1}" + (f": {record.outcome}" if end else ""))
        for artist in (track, boats, label):
            ax.draw_artist(artist)
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()))
    plt.close(fig)
    durations = [FRAME_MS] * (len(images) - 1) + [FRAME_MS * GIF_HOLD]
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0)
    return out.getvalue()


def gif_html(data: bytes, alt: str):
    """An IPython HTML object showing GIF `data` inline (no file beside the notebook needed)."""
    from html import escape

    from IPython.display import HTML

    if not data.startswith(b"GIF8"):
        raise RivernavError("gif_html takes the bytes of a GIF (as episode_gif returns), got other data")
    encoded = base64.b64encode(data).decode("ascii")
    return HTML(f'<img src="data:image/gif;base64,{encoded}" alt="{escape(alt)}" style="max-width:100%">')
