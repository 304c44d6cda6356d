r"""Movies of a run: the agents with trails, the beacons as they move, Theorem 1's orbit and a
time stamp.

:func:`animate` renders the frames off screen (matplotlib's Agg canvas, no display, no pyplot)
and writes

* **MP4** (H.264, yuv420p) through the ffmpeg binary that ships in the ``imageio-ffmpeg`` wheel,
  the optional extra ``pip install 'beaconpursuit[video]'``; asking for MP4 without it raises
  :class:`VideoUnavailableError` (a :class:`~beaconpursuit.errors.BeaconPursuitError` and an
  :class:`ImportError`), never a bare traceback from deep inside;
* **GIF** through Pillow, which matplotlib already needs, so GIF always works.

:func:`movie_suffix` picks ``.mp4`` when the extra is there and ``.gif`` otherwise.
``imageio_ffmpeg`` and Pillow are imported only inside the functions that write.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from .._types import FloatArray
from ..atomic import atomic_path
from ..checks import integer, positive, readonly, real
from ..errors import BeaconPursuitError, InvalidParameterError, show_value

if TYPE_CHECKING:  # pragma: no cover
    from ..simulation.trajectory import Trajectory
    from ..theory.equilibria import Equilibrium

__all__ = [
    "MOVIE_FORMATS",
    "Animation",
    "MovieError",
    "VideoUnavailableError",
    "animate",
    "movie_suffix",
    "video_available",
]

#: Formats :func:`animate` writes, by file suffix.
MOVIE_FORMATS: tuple[str, ...] = ("mp4", "gif")
#: A run counts as having reached an orbit when its final state is this close to it
#: (:func:`~beaconpursuit.theory.equilibria.identify_equilibrium`'s shape distance).
ORBIT_TOL = 1e-4
# Default frame sizes (pixels, multiples of 16 as H.264 wants); GIFs are kept in memory.
_DEFAULT_SIZE = {"mp4": (720, 720), "gif": (480, 480)}
_DPI = 100
_MARGIN = 0.08

Progress = Callable[[int, int], None]


class VideoUnavailableError(BeaconPursuitError, ImportError):
    """MP4 was asked for, but the ``[video]`` extra (imageio-ffmpeg) is not installed."""


class MovieError(BeaconPursuitError, RuntimeError):
    """The movie could not be written (ffmpeg failed; its message is included)."""


_NO_VIDEO = (
    "MP4 output needs the ffmpeg binary of the imageio-ffmpeg wheel, which is not installed: "
    "pip install 'beaconpursuit[video]' (or write a .gif, which needs only Pillow)"
)


@dataclasses.dataclass(frozen=True, eq=False)
class Animation:
    """What :func:`animate` wrote.

    Attributes
    ----------
    path : pathlib.Path
    format : {"mp4", "gif"}
    frames : int
        Number of frames written.
    size : (int, int)
        (width, height) in pixels.
    fps : float
    times : ndarray, shape (frames,)
        The simulation time of each frame.
    orbit : Equilibrium or None
        The circling equilibrium drawn (Theorem 1), if the run reaches one.
    writer : str
        "ffmpeg (imageio-ffmpeg binary)" or "Pillow".
    """

    path: Path
    format: str
    frames: int
    size: tuple[int, int]
    fps: float
    times: FloatArray
    orbit: Equilibrium | None
    writer: str


def video_available() -> bool:
    """True when the ``[video]`` extra is installed: MP4 can be written."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


def movie_suffix() -> str:
    """``".mp4"`` when MP4 can be written (the ``[video]`` extra), else ``".gif"``."""
    return ".mp4" if video_available() else ".gif"


def _load(trajectory_or_path: Any) -> Trajectory:
    from ..simulation.trajectory import Trajectory

    if isinstance(trajectory_or_path, Trajectory):
        return trajectory_or_path
    if isinstance(trajectory_or_path, str | PathLike):
        from ..files.store import read_trajectory

        return read_trajectory(trajectory_or_path)
    raise InvalidParameterError(
        "`trajectory_or_path` must be a Trajectory or the path of a NetCDF result file, "
        f"got {show_value(trajectory_or_path)}"
    )


def _movie_format(out: Path, format: str | None) -> str:
    fmt = (format if format is not None else out.suffix).lower().lstrip(".")
    if fmt not in MOVIE_FORMATS:
        raise InvalidParameterError(
            f"the movie format must be one of {', '.join(MOVIE_FORMATS)} (from `format` or the "
            f"suffix of `out`), got {show_value(fmt or str(out))}"
        )
    return fmt


def _frame_indices(T: int, max_frames: int) -> FloatArray:
    step = max(1, math.ceil(T / max_frames))
    idx = np.arange(0, T, step)
    if idx[-1] != T - 1:
        idx = np.append(idx, T - 1) if idx.size < max_frames else np.append(idx[:-1], T - 1)
    return idx


def _reached_orbit(traj: Trajectory) -> Equilibrium | None:
    setup = getattr(traj, "setup", None)
    if setup is not None and not setup.is_default():
        return None  # Theorem 1's orbit is drawn about the paper's beacon, on the ring
    if not traj.params.satisfies_a1_a3():
        return None
    from ..theory.equilibria import identify_equilibrium

    match = identify_equilibrium(traj.final_state, traj.params, tol=ORBIT_TOL)
    return match.equilibrium if match.matched else None


def _check_size(size: Any) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"`size` must be (width, height) in pixels, got {show_value(size)}"
        ) from None
    if w < 64 or h < 64 or w % 2 or h % 2:
        raise InvalidParameterError(
            f"`size` must be even and at least 64 pixels, got {show_value(size)}"
        )
    return w, h


class _Scene:
    """The artists of one movie, updated in place frame by frame."""

    def __init__(self, traj: Trajectory, size: tuple[int, int], orbit: Equilibrium | None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        from .plots.run import agent_colors_of, beacon_colors, beacon_layout

        self.traj = traj
        w, h = size
        self.fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        self.canvas = FigureCanvasAgg(self.fig)
        # Fixed axes (no layout engine), so nothing moves between frames.
        ax = self.fig.add_axes((0.11, 0.08, 0.85, 0.84))
        self.ax = ax
        xy = traj.states[..., :2]
        path, _ = beacon_layout(traj)
        self.beacon_path = path
        beacon = path[0, 0]
        lo = np.minimum(xy.reshape(-1, 2).min(axis=0), path.reshape(-1, 2).min(axis=0))
        hi = np.maximum(xy.reshape(-1, 2).max(axis=0), path.reshape(-1, 2).max(axis=0))
        if orbit is not None:
            lo = np.minimum(lo, beacon - orbit.rho_b)
            hi = np.maximum(hi, beacon + orbit.rho_b)
        center, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * (1 + 2 * _MARGIN)
        half = max(half, 1e-6)
        ax.set_xlim(center[0] - half * w / h, center[0] + half * w / h)
        ax.set_ylim(center[1] - half, center[1] + half)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.grid(True, alpha=0.25)
        colors = agent_colors_of(traj)
        self.trails = [
            ax.plot([], [], color=colors[i], lw=1.0, alpha=0.8)[0] for i in range(traj.n)
        ]
        self.heads = ax.scatter(xy[0, :, 0], xy[0, :, 1], s=28, color=colors, zorder=4)
        heading = traj.states[0, :, 2]
        self.arrows = ax.quiver(
            xy[0, :, 0], xy[0, :, 1], np.cos(heading), np.sin(heading), color=colors,
            angles="xy", scale=22, width=0.005, zorder=5,
        )  # fmt: skip
        k = path.shape[1]
        shades = beacon_colors(k)
        moving = [b for b in range(k) if np.any(path[:, b] != path[:1, b])]
        # a moving beacon leaves its path behind it, as an agent its trail
        self.beacon_trails = {
            b: ax.plot([], [], ls="--", lw=1.0, color=shades[b], zorder=2)[0] for b in moving
        }
        self.beacons = [
            ax.plot([path[0, b, 0]], [path[0, b, 1]], marker="*", ms=15, color=shades[b],
                    mec=shades[b] if k == 1 else "black", ls="none", zorder=6,
                    label=("beacon" if k == 1 else "beacons") if b == 0 else None)[0]
            for b in range(k)
        ]  # fmt: skip
        if orbit is not None:
            ax.add_patch(
                Circle(tuple(beacon), orbit.rho_b, fill=False, ls="--", lw=1.3, color="black",
                       zorder=3, label=rf"Theorem 1 orbit $\rho_b$ = {orbit.rho_b:.5g}")
            )  # fmt: skip
        ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
        self.stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                             fontsize=11, family="monospace",
                             bbox={"fc": "white", "ec": "0.7", "alpha": 0.85})  # fmt: skip
        name = traj.attrs.get("scenario_name") or f"{traj.n} agents"
        ax.set_title(f"{name}: {traj.status}", fontsize=10)

    def render(self, index: int, trail: float | None) -> np.ndarray:
        traj = self.traj
        t = traj.times
        first = 0 if trail is None else int(np.searchsorted(t, t[index] - trail, side="left"))
        xy = traj.states[first : index + 1, :, :2]
        for i, line in enumerate(self.trails):
            line.set_data(xy[:, i, 0], xy[:, i, 1])
        now = traj.states[index]
        self.heads.set_offsets(now[:, :2])
        self.arrows.set_offsets(now[:, :2])
        self.arrows.set_UVC(np.cos(now[:, 2]), np.sin(now[:, 2]))
        for b, marker in enumerate(self.beacons):
            marker.set_data(self.beacon_path[index, b, :1], self.beacon_path[index, b, 1:])
        for b, line in self.beacon_trails.items():
            line.set_data(self.beacon_path[: index + 1, b, 0], self.beacon_path[: index + 1, b, 1])
        self.stamp.set_text(f"t = {t[index]:8.2f}")
        self.canvas.draw()
        rgba = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[..., :3])


def _frames(scene: _Scene, indices: FloatArray, trail: float | None, progress: Progress | None):
    total = len(indices)
    for done, index in enumerate(indices, start=1):
        frame = scene.render(int(index), trail)
        if progress is not None:
            progress(done, total)
        yield frame


def _ffmpeg_exe() -> str:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoUnavailableError(_NO_VIDEO) from None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError as err:  # pragma: no cover - a wheel without its binary
        raise VideoUnavailableError(f"{_NO_VIDEO} ({err})") from None


def _write_mp4(
    path: Path, frames: Iterator[np.ndarray], size: tuple[int, int], fps: float, target: Path
) -> int:
    """Pipe raw RGB frames into the ffmpeg binary of imageio-ffmpeg (H.264, yuv420p).

    ``path`` is the file ffmpeg writes; ``target`` the name errors give (the file it becomes).

    ffmpeg is driven directly rather than through ``imageio_ffmpeg.write_frames``, whose
    clean-up can leave the pipes to the garbage collector when ffmpeg has already exited.
    """
    import contextlib
    import subprocess

    w, h = size
    cmd = [
        _ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264",
        "-pix_fmt", "yuv420p", "-crf", "20", "-movflags", "+faststart", str(path),
    ]  # fmt: skip
    count = 0
    with subprocess.Popen(
        cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdin is not None and proc.stderr is not None  # for type checkers
        try:
            for frame in frames:
                proc.stdin.write(frame.tobytes())
                count += 1
        except BrokenPipeError:
            pass  # ffmpeg stopped; its message is read below
        finally:
            with contextlib.suppress(BrokenPipeError):
                proc.stdin.close()
        message = proc.stderr.read().decode(errors="replace").strip()
        code = proc.wait()
    if code != 0:
        raise MovieError(
            f"ffmpeg could not write {show_value(str(target))} (exit status {code}): {message}"
        )
    return count


def _write_gif(path: Path, frames: Iterator[np.ndarray], fps: float) -> int:
    from PIL import Image

    images = [Image.fromarray(frame).quantize(colors=255, dither=Image.Dither.NONE)
              for frame in frames]  # fmt: skip
    if not images:  # pragma: no cover - there is always at least one frame
        raise InvalidParameterError("no frames to write")
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=max(1, round(1000.0 / fps)),
        loop=0, optimize=False,
    )  # fmt: skip
    return len(images)


def animate(
    trajectory_or_path: Trajectory | str | PathLike[str],
    out: str | PathLike[str],
    *,
    fps: float = 25.0,
    trail: float | None = 10.0,
    max_frames: int = 300,
    size: tuple[int, int] | None = None,
    format: str | None = None,
    orbit: bool = True,
    progress: Progress | None = None,
) -> Animation:
    """Write a movie of a run: trails, the beacon, Theorem 1's orbit and a time stamp.

    Parameters
    ----------
    trajectory_or_path : Trajectory or path-like
        A run, or a NetCDF file written by ``beaconpursuit run`` (read with
        :func:`~beaconpursuit.files.store.read_trajectory`).
    out : path-like
        The movie file; its suffix (``.mp4`` or ``.gif``) picks the format unless ``format``
        is given. Missing folders are created; an existing file is replaced atomically: a
        failed or interrupted write leaves it as it was.
    fps : float
        Frames per second of the movie.
    trail : float or None
        Length of each agent's trail in simulation time units; None draws the whole past,
        0 none.
    max_frames : int
        At most this many frames, evenly spaced over the saved times (the last one always
        included).
    size : (int, int), optional
        (width, height) in pixels, even numbers; default 720 x 720 for MP4, 480 x 480 for GIF.
    format : {"mp4", "gif"}, optional
    orbit : bool
        Draw the circle of the circling equilibrium (Theorem 1) when the run ends on one
        (within ``ORBIT_TOL``); never drawn when A1-A3 fail or no equilibrium is reached.
    progress : callable, optional
        ``progress(done, total)`` after each frame is rendered.

    Returns
    -------
    Animation

    Raises
    ------
    VideoUnavailableError
        For MP4 without the ``[video]`` extra.
    InvalidParameterError
        For a bad option or an unknown format.
    MovieError
        If ffmpeg fails while writing.
    """
    traj = _load(trajectory_or_path)
    path = Path(out)
    fmt = _movie_format(path, format)
    fps = positive("fps", fps)
    trail = real("trail", trail, at_least=0.0, or_none=True)
    max_frames = integer("max_frames", max_frames, 1)
    dims = _check_size(_DEFAULT_SIZE[fmt] if size is None else size)
    if progress is not None and not callable(progress):
        raise InvalidParameterError(
            f"`progress` must be callable or None, got {show_value(progress)}"
        )
    if fmt == "mp4":
        _ffmpeg_exe()  # fail before rendering anything
    reached = _reached_orbit(traj) if orbit else None
    indices = _frame_indices(traj.times.size, max_frames)
    scene = _Scene(traj, dims, reached)
    frames = _frames(scene, indices, trail, progress)
    with atomic_path(path) as part:
        if fmt == "mp4":
            count = _write_mp4(part, frames, dims, fps, path)
            writer = "ffmpeg (imageio-ffmpeg binary)"
        else:
            count = _write_gif(part, frames, fps)
            writer = "Pillow"
    times = readonly(traj.times[indices])
    return Animation(path, fmt, count, dims, fps, times, reached, writer)
