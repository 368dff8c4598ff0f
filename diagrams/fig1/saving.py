"""Saving a figure drawn with the constrained layout, laid out once.

``Figure.savefig`` on a figure with a layout engine draws it twice: once with rendering
switched off, only for the layout, then again for the file. `save_figure` runs the layout
engine itself and saves the figure with the layout then fixed, which skips the first draw's
rendering-off pass through every artist (a PNG with the same pixels: the layout is computed
by the same renderer at the same resolution; tests/test_figures.py compares them). Other
formats, and figures without the constrained layout, go through ``savefig`` as they are.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine

__all__ = ["save_figure"]


def save_figure(fig: Figure, path: str | Path, dpi: float, fmt: str = "png") -> None:
    """``fig.savefig(path, dpi=dpi, format=fmt)``, with a PNG of a constrained-layout figure
    laid out once (the same pixels); the figure's dpi and layout engine are restored."""
    engine = fig.get_layout_engine()
    if fmt != "png" or not isinstance(engine, ConstrainedLayoutEngine):
        fig.savefig(path, dpi=dpi, format=fmt)
        return
    FigureCanvasAgg(fig)  # the canvas savefig draws a PNG on, made the figure's own
    own_dpi = fig.dpi
    try:
        fig.set_dpi(dpi)  # the layout measures the text as the file will have it
        engine.execute(fig)
        fig.set_layout_engine("none")
        fig.savefig(path, dpi=dpi, format=fmt)
    finally:
        fig.set_layout_engine(engine)
        fig.set_dpi(own_dpi)
