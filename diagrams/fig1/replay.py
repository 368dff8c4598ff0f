"""The robot's run, replayed in the browser: ``replay.html``, one self-contained page.

`write_replay(results, out)` rebuilds the run's case from its ``results.npz``
(`diagrams.fig1.animation.load_run`), gathers what the page draws
(`diagrams.fig1.replay_data.replay_data`: the robot's forward kinematics at 30 frames per
simulated second, the main signals, every logged signal decimated by its envelope) and writes
one HTML file holding that data (JSON) and plotly.js (taken from the Python package
``plotly``, so the page needs no network, ever) with the small viewer ``replay.js`` beside
this module. The page: the robot in 3-D (drag to turn it), a timeline (slider, play at a
chosen speed, a click on any time plot jumps there), on the same time axis the tracking error,
the joint speeds over their limits, the active constraints and the switching gains against
their bounds, and any logged signal picked from a list. `read_page_data` reads the data back
from a page.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path
from typing import Any

from .replay_data import BINS, replay_data

__all__ = ["PlotlyNotFoundError", "page_html", "plotly_js", "read_page_data",
           "replay_command", "replay_into", "replay_target", "write_replay"]

#: The viewer's script (package data).
VIEWER = Path(__file__).with_name("replay.js")


class PlotlyNotFoundError(RuntimeError):
    """The Python package ``plotly`` (whose plotly.js the page embeds) is not installed."""


def plotly_js() -> str:
    """The plotly.js that the Python package ``plotly`` ships (`PlotlyNotFoundError` if the
    package is not installed, naming what to install)."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError:
        raise PlotlyNotFoundError(
            "the browser replay embeds plotly.js from the Python package plotly, which is not "
            "installed: pip install plotly (or pip install 'smcosim[replay]')") from None
    return get_plotlyjs()


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<link rel="icon" href="data:,">
<style>
body {{ font-family: sans-serif; margin: 0; }}
#bar {{ display: flex; gap: 0.8em; align-items: center; padding: 6px 10px;
       border-bottom: 1px solid #ddd; font-size: 14px; }}
#time {{ flex: 1; }}
#clock {{ font-family: monospace; white-space: pre; min-width: 36em; }}
#main {{ display: flex; height: calc(100vh - 44px); }}
#robot {{ width: 44%; height: 100%; }}
#right {{ width: 56%; height: 100%; display: flex; flex-direction: column; }}
#pickbar {{ padding: 4px 10px; font-size: 13px; }}
#signals {{ flex: 1; position: relative; }}
#cursor {{ position: absolute; width: 0; border-left: 1.5px solid black; z-index: 10;
          pointer-events: none; display: none; }}
</style>
<script>{plotly}</script>
</head><body>
<div id="bar"><button id="play">▶ play</button>
<label>speed <select id="speed"><option value="0.25">¼×</option><option value="0.5">½×</option>
<option value="1" selected>1×</option><option value="2">2×</option></select></label>
<input type="range" id="time" min="0" max="0" step="1" value="0" aria-label="time">
<span id="clock"></span></div>
<div id="main"><div id="robot"></div><div id="right">
<div id="pickbar"><span id="title"></span> &nbsp;
<label>any logged signal: <select id="pick"></select></label></div>
<div id="signals"><div id="cursor"></div></div></div></div>
<script type="application/json" id="replay-data">{data}</script>
<script>{viewer}</script>
</body></html>
"""


def page_html(data: dict[str, Any]) -> str:
    """The replay page of ``data`` (`replay_data`): plotly.js, the data, the viewer."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return _PAGE.format(title=html.escape(f"smcosim replay: {data['title']}"),
                        plotly=plotly_js(), data=text.replace("<", "\\u003c"),
                        viewer=VIEWER.read_text(encoding="utf-8"))


def read_page_data(path: str | Path) -> dict[str, Any]:
    """The data embedded in a replay page (``ValueError`` naming the file if it has none)."""
    found = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>',
                      Path(path).read_text(encoding="utf-8"), flags=re.S)
    if found is None:
        raise ValueError(f"{path}: not a replay page of smcosim (no replay-data)")
    data = json.loads(found.group(1))
    if data.get("format") != "smcosim-replay":
        raise ValueError(f"{path}: not a replay page of smcosim (format "
                         f"{data.get('format')!r})")
    return data


def replay_target(out: str | Path) -> Path:
    """The page ``--out`` names: ``FILE.html`` itself, else ``DIR/replay.html`` (DIR is made
    if its parent exists); a `ValueError` naming ``--out`` otherwise."""
    out = Path(out)
    if out.suffix.lower() == ".html":
        if not out.absolute().parent.is_dir():
            raise ValueError(f"--out {str(out)!r}: no folder {str(out.absolute().parent)!r}")
        return out
    if out.suffix and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: a folder, or a file ending in .html")
    if not out.absolute().parent.is_dir():
        raise ValueError(f"--out {str(out)!r}: no folder {str(out.absolute().parent)!r}")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: a file that is not .html")
    return out / "replay.html"


def write_replay(results: str | Path, out: str | Path, *, fps: float = 30.0, build: Any = None,
                 bins: int = BINS) -> tuple[Path, dict[str, Any]]:
    """Write the replay page of the run saved in ``results``; returns ``(page, data)``.

    Parameters
    ----------
    results : str or Path
        A ``results.npz`` of ``smcosim run`` (a Fig. 1 run of the spray task).
    out : str or Path
        ``FILE.html``, or a folder that gets ``replay.html`` (`replay_target`).
    fps : float
        Frames per simulated second of the timeline.
    build : callable or "module:attr", optional
        The case's build function, for a file whose metadata does not name it.
    bins : int
        Envelope bins of a decimated signal (`diagrams.fig1.replay_data.envelope`).

    Raises
    ------
    ValueError
        A bad option (named), before the results are read.
    diagrams.fig1.animation.AnimationError
        A results file that cannot be replayed (the message names the file and why).
    PlotlyNotFoundError
        The Python package ``plotly`` is not installed (checked before the results are read).
    """
    from .animation import load_run

    if not (isinstance(fps, (int, float)) and fps > 0):
        raise ValueError(f"--fps must be > 0, got {fps!r}")
    page = replay_target(out)
    plotly_js()  # the missing package is said before any time is spent
    data = replay_data(load_run(results, build=build), fps=fps, bins=bins)
    text = page_html(data)
    page.parent.mkdir(exist_ok=True)
    tmp = page.with_name(page.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(page)
    return page, data


def replay_into(folder: Path) -> Path:
    """``smcosim run --replay``: ``folder/replay.html`` from ``folder/results.npz``."""
    return write_replay(folder / "results.npz", folder / "replay.html")[0]


def replay_command(args: Any) -> int:
    """``smcosim replay`` with the options of `diagrams.cli.replay`."""
    import sys

    build = None
    if args.case is not None:
        from diagrams.registry import case

        build = case(args.case).load("build")
    page, data = write_replay(args.results, args.out, fps=args.fps, build=build)
    sys.stdout.write(f"wrote {page} ({len(data['frames']['t'])} frames at {args.fps:g} fps, "
                     f"{len(data['signals'])} signals, {page.stat().st_size / 1e6:.1f} MB)\n")
    return 0
