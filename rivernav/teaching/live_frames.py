"""Figures that widgets redraw in place: the still parts drawn once, only what moves drawn again.

A `LiveFrame` holds one matplotlib `Figure` on its own Agg canvas (outside pyplot, so the inline backend
never shows a stale copy of it). Its artists are made once, on fixed axes; the ones a control changes are
marked `moving`. The first `png()` draws the whole figure without them and keeps that picture; every
`png()` then restores it, draws the moving artists over it with their new data (matplotlib's blitting:
`copy_from_bbox` / `restore_region`, what `matplotlib.animation` does) and encodes the pixels with a
fast PNG level. Ticks, labels, legends and maps are never laid out again, which is most of a full draw.

`FrameCache` keeps the PNGs already made, so moving a control back to a value it had costs nothing, and
`image_widget(render, controls)` shows `render(**values)` (PNG bytes) in one `ipywidgets.Image`, drawn at
once and replaced when a control moves (no Output capture, which can hang a headless kernel:
`rivernav.teaching.hybrid_widgets`). Where a control has a few dozen values, `stacked_widget` draws them all
up front and lets the browser switch between them (no kernel round trip at all).
"""

from __future__ import annotations

import io
from collections import OrderedDict
from collections.abc import Callable, Hashable
from contextlib import contextmanager

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rivernav.errors import RivernavError

# Our choice: the inline backend's resolution, so a widget's figure looks like the notebook's other figures.
WIDGET_DPI = 100
# Our choice: zlib level 1 encodes a 1,000 x 500 figure about 5x faster than the default level 6 for a file
# about 1.5x larger; the bytes go to a browser on the same machine or network, so time matters more than size.
PNG_LEVEL = 1
# Our choice: frames kept per widget; a 100 dpi frame is 30-120 kB, so 256 of them stay under ~30 MB.
CACHED_FRAMES = 256


def encode_png(canvas: FigureCanvasAgg) -> bytes:
    """The canvas's pixels as PNG bytes (RGB, zlib level `PNG_LEVEL`)."""
    from PIL import Image

    width, height = canvas.get_width_height(physical=True)
    image = Image.frombuffer("RGBA", (width, height), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    buffer = io.BytesIO()
    image.convert("RGB").save(buffer, format="png", compress_level=PNG_LEVEL)
    return buffer.getvalue()


class LiveFrame:
    """One figure redrawn in place: `moving(*artists)` marks what changes; `png()` draws a frame."""

    def __init__(self, figsize: tuple[float, float], dpi: int = WIDGET_DPI):
        self.figure = Figure(figsize=figsize, dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        self._moving: list = []
        self._still = None  # the still artists' pixels, kept after the first frame
        self.frames = 0  # frames drawn so far (tests count them)

    def moving(self, *artists):
        """Mark artists a control changes: full draws skip them, every frame draws them over the still picture."""
        for artist in artists:
            artist.set_animated(True)
        self._moving.extend(artists)
        return artists

    @contextmanager
    def whole(self):
        """The figure with its moving artists drawn like the others, for `savefig` (a report's copy)."""
        for artist in self._moving:
            artist.set_animated(False)
        try:
            yield self.figure
        finally:
            for artist in self._moving:
                artist.set_animated(True)

    def png(self) -> bytes:
        """The figure as it is now, as PNG bytes: the kept still picture with the moving artists over it."""
        if self._still is None:
            self.canvas.draw()
            self._still = self.canvas.copy_from_bbox(self.figure.bbox)
        else:
            self.canvas.restore_region(self._still)
        for artist in self._moving:
            if artist.get_visible():
                self.figure.draw_artist(artist)
        self.frames += 1
        return encode_png(self.canvas)


class FrameCache:
    """PNG frames by key, the oldest dropped beyond `size`: a value seen before is shown without drawing."""

    def __init__(self, draw: Callable[[Hashable], bytes], size: int = CACHED_FRAMES):
        self._draw, self._size = draw, int(size)
        self._frames: OrderedDict = OrderedDict()
        self.drawn = 0  # frames drawn (misses); tests count them

    def __call__(self, key: Hashable) -> bytes:
        if key in self._frames:
            self._frames.move_to_end(key)
            return self._frames[key]
        png = self._draw(key)
        self.drawn += 1
        self._frames[key] = png
        if len(self._frames) > self._size:
            self._frames.popitem(last=False)
        return png

    def __len__(self) -> int:
        return len(self._frames)


def png_size(png: bytes) -> tuple[int, int]:
    """(width, height) in pixels from a PNG's IHDR chunk (bytes 16-23, big-endian)."""
    return int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")


def image_stack(frames: list[bytes], selected: int = 0):
    """An `ipywidgets.Stack` of one Image per PNG frame, showing `frames[selected]`: the browser swaps the shown
    frame itself when a control is linked to its `selected_index` (`jslink`), with no round trip to the kernel
    (so it also answers in a static page, the course book, where no kernel runs)."""
    import ipywidgets as widgets

    images = [widgets.Image(value=png, format="png", layout=widgets.Layout(width=f"{png_size(png)[0]}px",
                                                                           max_width="100%")) for png in frames]
    return widgets.Stack(images, selected_index=int(selected))


def stacked_widget(frames, controls: list, note: str = ""):
    """Controls over nested stacks of pre-drawn frames, switched in the browser (`image_stack`, `jslink`).

    `frames` nests one list level per control, outermost first (frames[i][j] for controls (a, b)), and every
    control is a selection widget (SelectionSlider, ToggleButtons) whose `index` picks the level's entry."""
    import ipywidgets as widgets

    links = []

    def build(level, depth: int):
        control = controls[depth]
        if depth == len(controls) - 1:
            stack = image_stack(level, control.index)
        else:
            stack = widgets.Stack([build(inner, depth + 1) for inner in level], selected_index=control.index)
        links.append(widgets.jslink((control, "index"), (stack, "selected_index")))
        return stack

    if len(frames) != len(controls[0].options):
        raise RivernavError(f"{len(frames)} frames for {len(controls[0].options)} options of the first control; "
                            "give one frame (or one nested list) per option")
    parts = [widgets.HBox(list(controls))]
    if note:
        parts.append(widgets.HTML(f"<i>{note}</i>"))
    box = widgets.VBox([*parts, build(frames, 0)])
    box.links = links  # (control, "index") -> (stack, "selected_index"), the browser's side of every move
    return box


def shown_frame(box) -> bytes:
    """The PNG a `stacked_widget` shows for its controls' present values: each link applied as the browser
    applies it, then the selected child followed down to its Image (for headless tests)."""
    for link in box.links:
        (control, _), (stack, _) = link.source, link.target
        stack.selected_index = control.index
    shown = box.children[-1]
    while not hasattr(shown, "format"):
        shown = shown.children[shown.selected_index]
    return bytes(shown.value)


def image_widget(render: Callable[..., bytes], controls: dict, note: str = "", text: Callable[..., str] | None = None,
                 rows: list[list[str]] | None = None):
    """Controls above one Image of `render(**values)` (PNG bytes): drawn now, again whenever a control moves.

    `text(**values)`, if given, fills an HTML line under the image; `rows` groups the controls by name into
    rows (default: one row). The image is shown at its own size, never wider than the page."""
    import ipywidgets as widgets

    def values() -> dict:
        return {name: control.value for name, control in controls.items()}

    first = render(**values())
    image = widgets.Image(value=first, format="png",
                          layout=widgets.Layout(width=f"{png_size(first)[0]}px", max_width="100%"))
    caption = widgets.HTML(text(**values())) if text is not None else None

    def redraw(_change=None):
        now = values()
        image.value = render(**now)
        if caption is not None:
            caption.value = text(**now)

    for control in controls.values():
        control.observe(redraw, "value")
    groups = rows or [list(controls)]
    parts = [widgets.HBox([controls[name] for name in group]) for group in groups]
    if note:
        parts.append(widgets.HTML(f"<i>{note}</i>"))
    parts.append(image)
    if caption is not None:
        parts.append(caption)
    return widgets.VBox(parts)
