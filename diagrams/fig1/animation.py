"""The robot's run, replayed: an MP4 or GIF of a finished Fig. 1 run of the spray task.

`load_run(path)` rebuilds a run's `CaseStudy` from its ``results.npz`` (the case's build
function and parameter class are in the file's metadata, ``"build"`` and ``"params_type"``,
written by `diagrams.fig1.case.run_case`); `Animation(case, fps=, speed=)` precomputes the
forward kinematics of every frame in one vectorised CasADi map (`diagrams.fig1.rows.map_rows`)
and draws frame ``k`` by moving a few artists (`Animation.draw_frame`); `Animation.save`
writes the file, restoring the rendered background of the static scene (the canvas planes,
the desired path) for every frame and drawing only the moving artists on it (blitting), so no
frame rebuilds the figure.

What a frame shows: the robot as the polyline through the base, the chain's own frame origins
(`blocks.robot.SerialChain.frames`) and the nozzle, the nozzle-to-tool-point line, the
tool point ``p = l(q)`` of eq (1), the characteristic points ``p_1 .. p_P`` of eqs (36)-(37)
(red while a constraint ``p{i}e``/``p{i}f`` of the RRS set is active, φ_RR,i >= 0, eq (25)),
the canvas of Section 7.3 (x) and the side planes (xi), the desired path ``p_ref`` of eq (40),
the trace of ``p`` while spraying (t >= t_1mm), and t, λ and the tracking error ‖p*_ref − p‖.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from matplotlib.figure import Figure

from diagrams.progress import Progress
from diagrams.registry import UnknownCaseError, resolve
from diagrams.results import Results, ResultsFormatError

from .case import CaseStudy
from .rows import map_rows

__all__ = ["Animation", "AnimationError", "FramePoses", "frame_poses", "load_run"]

#: The signals a results file must hold to be replayed.
NEEDED = ("robot.q", "lam.lam", "path.p_ref")


class AnimationError(ValueError):
    """A results file that cannot be replayed (the message names the file and why)."""


def load_run(path: str | Path, build: Any = None) -> CaseStudy:
    """The `CaseStudy` of the run saved in ``path``.

    Parameters
    ----------
    path : str or Path
        A ``results.npz`` written by ``smcosim run`` (`diagrams.results.Results.save`).
    build : callable or "module:attr", optional
        The case's build function, for a file whose metadata does not name it.

    Raises
    ------
    AnimationError
        Not a results file (`ResultsFormatError`, named), not a Fig. 1 run, or no build.
    """
    try:
        res = Results.load(path)
    except ResultsFormatError as exc:
        raise AnimationError(f"cannot replay {path}: {exc}") from None
    meta = res.metadata
    missing = [n for n in NEEDED if n not in res]
    if meta.get("diagram") != "fig1" or missing:
        raise AnimationError(f"cannot replay {path}: not a run of the Fig. 1 scheme (diagram "
                             f"{meta.get('diagram')!r}; missing signals {missing})")
    ref = build if build is not None else meta.get("build")
    if ref is None or "params" not in meta:
        raise AnimationError(f"cannot replay {path}: its metadata names no case build "
                             "function (a file written before replays; give --case NAME)")
    try:
        build_fn = resolve(ref, f"{path} build")
        params = None
        if meta.get("params_type"):
            params = resolve(meta["params_type"], f"{path} params_type")(**meta["params"])
    except (UnknownCaseError, ImportError, TypeError) as exc:
        raise AnimationError(f"cannot replay {path}: {exc}") from None
    model = build_fn(params)
    n = res["robot.q"].shape[1]
    if model.task.chain.n != n:
        raise AnimationError(f"cannot replay {path}: its robot has {n} joints, the case's "
                             f"{model.task.chain.name!r} {model.task.chain.n}")
    return CaseStudy(model, res)


@dataclass
class FramePoses:
    """Everything that moves, at every frame (precomputed).

    Attributes
    ----------
    t : ndarray (F,)  frame times, s (simulated).
    index : ndarray (F,)  base tick of each frame.
    links : ndarray (F, 3, L)  the robot's polyline: base, frame origins, nozzle.
    points : ndarray (F, 3, P)  characteristic points p_1 .. p_P, eqs (36)-(37).
    tool : ndarray (F, 3)  tool point p = l(q), eq (1).
    active : ndarray (F, P) of bool  a constraint of point i active, eq (25).
    """

    t: np.ndarray
    index: np.ndarray
    links: np.ndarray
    points: np.ndarray
    tool: np.ndarray
    active: np.ndarray


def frame_poses(case: CaseStudy, t: np.ndarray) -> FramePoses:
    """What moves at the times ``t`` (s): the robot's state held there (the last base tick at
    or before each time, as `Results.at`), its forward kinematics in one CasADi map."""
    task = case.model.task
    idx = np.clip(np.searchsorted(case.t, t + 1e-12, side="right") - 1, 0, len(case.t) - 1)
    full = ca.vertcat(task.q, task.q_held)
    origins = task.chain.link_origins(full)
    nozzle = task.endpoints[:, -1]
    fn = ca.Function("frame_poses", [task.q], [ca.horzcat(ca.DM.zeros(3, 1), origins, nozzle),
                                               task.endpoints, task.p])
    L, P, tool = map_rows(fn, case.q[idx])  # one map over every frame
    F = len(t)
    links = L.reshape(3, F, -1).transpose(1, 0, 2)
    points = P.reshape(3, F, -1).transpose(1, 0, 2)
    names = case.model.rrs_constraints.names
    t_phi = case.time("phi_rr")
    k = np.clip(np.searchsorted(t_phi, case.t[idx] + 1e-12, side="right") - 1, 0, None)
    act_rr = case.active_rr[k]
    active = np.zeros((F, points.shape[2]), bool)
    for j, name in enumerate(names):
        m = re.fullmatch(r"p(\d+)[a-z]*", name)
        if m and 1 <= int(m.group(1)) <= points.shape[2]:
            active[:, int(m.group(1)) - 1] |= act_rr[:, j]
    return FramePoses(t, idx, links, points, tool.T, active)


class Animation:
    """The replay of a run: a figure whose artists `draw_frame` moves.

    Parameters
    ----------
    case : CaseStudy
        The finished run (`load_run`).
    fps : float
        Frames per second of the file.
    speed : float
        Simulated seconds per second of video (2: twice as fast).
    size : (float, float)
        Figure size, inches (at ``dpi``).
    """

    def __init__(self, case: CaseStudy, fps: float = 30.0, speed: float = 1.0,
                 size: tuple[float, float] = (6.4, 4.8), dpi: int = 100) -> None:
        for name, v in (("fps", fps), ("speed", speed)):
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"Animation: {name} must be a number > 0, got {v!r}")
        self.case, self.fps, self.speed = case, float(fps), float(speed)
        t_end = float(case.t[-1])
        n_frames = int(np.floor(t_end / speed * fps + 1e-9)) + 1
        self.poses = frame_poses(case, np.arange(n_frames) * speed / fps)
        self.fig = Figure(figsize=size, dpi=dpi)
        self._build()

    @property
    def frames(self) -> int:
        """Number of frames."""
        return len(self.poses.t)

    def _build(self) -> None:
        case, lay, ps = self.case, self.case.layout, self.poses
        ax = self.ax = self.fig.add_axes((0.22, 0.0, 0.78, 0.92), projection="3d")
        p_ref = case.sig("p_ref")
        ax.plot(*p_ref[:: max(1, len(p_ref) // 2000)].T, ls=":", color="C0", lw=1.0,
                label=r"desired path $p_{ref}$")
        x0 = float(p_ref[0, 0])
        ax.plot([x0] * 5, [lay.y_a, lay.y_b, lay.y_b, lay.y_a, lay.y_a],
                [lay.z_c, lay.z_c, lay.z_d, lay.z_d, lay.z_c], color="0.5", lw=0.8, ls="--",
                label="canvas planes a, b, c, d")
        allpts = np.concatenate([ps.links.transpose(0, 2, 1).reshape(-1, 3), p_ref])
        lo, hi = allpts.min(axis=0), allpts.max(axis=0)
        for y in (lay.y_e, lay.y_f):
            ax.plot([lo[0], hi[0]], [y, y], [lo[2], lo[2]], color="0.7", lw=0.8)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(np.maximum(hi - lo, 0.05)))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.view_init(elev=22, azim=-125)
        (self.links,) = ax.plot([], [], [], color="k", lw=2.5, marker="o", ms=3, label="links")
        (self.nozzle_line,) = ax.plot([], [], [], color="k", ls="--", lw=1.2)
        (self.tool,) = ax.plot([], [], [], ls="none", marker="o", ms=5, color="C3",
                               label="tool point p")
        (self.trace,) = ax.plot([], [], [], color="C3", lw=1.0, label="trace (spraying)")
        (self.free,) = ax.plot([], [], [], ls="none", marker="s", ms=4, color="C2",
                               label="points (RRS inactive)")
        (self.hot,) = ax.plot([], [], [], ls="none", marker="s", ms=6, color="red",
                              label="points (RRS active)")
        self.fig.legend(loc="center left", fontsize=6, frameon=False)
        self.text = self.fig.text(0.01, 0.95, "", fontsize=9, family="monospace")
        self.moving = [self.links, self.nozzle_line, self.tool, self.trace, self.free, self.hot,
                       self.text]
        for a in self.moving:
            a.set_animated(True)
        self._lam = self.case.sig("lam")[:, 0]
        self._t_lam = self.case.time("lam")
        self._spray_from = self.case.t_1mm if self.case.t_1mm is not None else np.inf

    def draw_frame(self, k: int) -> list[Any]:
        """Set the moving artists' data to frame ``k``; returns them."""
        if not 0 <= k < self.frames:
            raise IndexError(f"Animation.draw_frame: frame {k} of {self.frames} (0 .. "
                             f"{self.frames - 1})")
        ps, case = self.poses, self.case
        L, P, p = ps.links[k], ps.points[k], ps.tool[k]
        self.links.set_data_3d(*L)
        self.nozzle_line.set_data_3d(*np.column_stack([L[:, -1], p]))
        self.tool.set_data_3d([p[0]], [p[1]], [p[2]])
        on = ps.active[k]
        self.hot.set_data_3d(*P[:, on])
        self.free.set_data_3d(*P[:, ~on])
        i = ps.index[k]
        i0 = int(np.searchsorted(case.t, self._spray_from))
        tr = case.p[i0: i + 1: max(1, (i + 1 - i0) // 1500 + 1)] if i >= i0 else np.empty((0, 3))
        self.trace.set_data_3d(*tr.T)
        j = max(int(np.searchsorted(self._t_lam, case.t[i] + 1e-12, side="right")) - 1, 0)
        self.text.set_text(f"t = {case.t[i]:6.3f} s   λ = {self._lam[j]:5.3f}   "
                           f"‖p*ref − p‖ = {1e3 * case.e_norm[i]:7.2f} mm")
        return self.moving

    def save(self, out: str | Path, progress: bool | None = None) -> Path:
        """Write the replay to ``out`` (``.mp4`` through imageio-ffmpeg's ffmpeg, ``.gif``
        through Pillow); ``progress``: a bar on stderr (None: on a terminal)."""
        out = Path(out)
        kind = out.suffix.lower()
        if kind not in (".mp4", ".gif"):
            raise ValueError(f"--out {str(out)!r}: the replay is written as .mp4 or .gif")
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = FigureCanvasAgg(self.fig)
        canvas.draw()  # the static scene, once
        background = canvas.copy_from_bbox(self.fig.bbox)
        bar = Progress(self.frames / self.fps, enabled=progress)
        sink = _mp4_sink(out, self.fps, canvas) if kind == ".mp4" else _gif_sink(out, self.fps)
        try:
            for k in range(self.frames):
                canvas.restore_region(background)
                for a in self.draw_frame(k):
                    self.ax.draw_artist(a) if a is not self.text else self.fig.draw_artist(a)
                sink(np.asarray(canvas.buffer_rgba())[..., :3].copy())
                bar.update(k / self.fps, (k + 1) / self.frames)
        finally:
            sink(None)
            bar.close()
        return out


def _mp4_sink(out: Path, fps: float, canvas: Any) -> Callable[[np.ndarray | None], None]:
    import imageio_ffmpeg

    w, h = canvas.get_width_height()
    writer = imageio_ffmpeg.write_frames(str(out), (w, h), fps=fps, quality=7,
                                         macro_block_size=2, output_params=["-an"])
    writer.send(None)

    def sink(frame: np.ndarray | None) -> None:
        if frame is None:
            writer.close()
        else:
            writer.send(np.ascontiguousarray(frame))
    return sink


def _gif_sink(out: Path, fps: float) -> Callable[[np.ndarray | None], None]:
    """GIF frames through Pillow; a GIF's frame delay is whole hundredths of a second, so an
    ``fps`` whose delay is not gets the nearest one, with a warning saying the rate played."""
    from PIL import Image

    centis = max(1, round(100 / fps))
    if abs(centis - 100 / fps) > 1e-9:
        warnings.warn(f"{out}: a GIF's frame delay is whole 1/100 s; {fps:g} fps is written "
                      f"as {centis / 100:g} s per frame ({100 / centis:g} fps)", stacklevel=4)
    frames: list[Any] = []

    def sink(frame: np.ndarray | None) -> None:
        if frame is not None:
            frames.append(Image.fromarray(frame).quantize(colors=64))
        elif frames:
            frames[0].save(out, save_all=True, append_images=frames[1:], loop=0,
                           duration=10 * centis, optimize=True)
    return sink
