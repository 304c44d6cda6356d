"""Movies of a run: MP4 through imageio-ffmpeg and GIF through Pillow decode to what was asked."""

from __future__ import annotations

import gc
import subprocess
import sys
import warnings

import numpy as np
import pytest

from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate
from beaconpursuit.theory.equilibria import leftmost_equilibria
from beaconpursuit.views import animate as A
from optional import require_module


@pytest.fixture(scope="module")
def near_orbit():
    """A short run from a slightly perturbed stable circling equilibrium (it stays on it)."""
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    eq = leftmost_equilibria(p)[0]
    rng = np.random.default_rng(7)
    start = eq.place(p.beacon) + 1e-7 * rng.standard_normal((5, 3))
    return simulate(p, start, 5.0, dt=0.05, save_every=2, attrs={"scenario_name": "orbit"}), eq


@pytest.fixture(scope="module")
def spiral():
    p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12, alpha=7 * np.pi / 12)
    from beaconpursuit.simulation.initial import ring_state

    return simulate(p, ring_state(3, 1.0, direction=-1), 4.0, dt=0.05, save_every=2)


def _ffmpeg_frames(path):
    """Every frame of an MP4 as imageio decodes it: shape (frames, h, w, 3)."""
    iio = require_module("imageio.v3", "imageio is not installed")
    require_module("imageio_ffmpeg", "the [video] extra is not installed")
    # imageio-ffmpeg's reader skips closing ffmpeg's pipes when ffmpeg has already exited,
    # leaving them to the garbage collector (a race, seen as a ResourceWarning under
    # strict pytest); collect them here, inside the filter.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        frames = iio.imread(path, index=None, plugin="FFMPEG")
        gc.collect()
    return frames


def test_mp4_decodes_with_the_frames_and_size_asked_for(near_orbit, tmp_path):
    require_module("imageio_ffmpeg", "the [video] extra is not installed")
    traj, eq = near_orbit
    calls = []
    movie = A.animate(
        traj,
        tmp_path / "sub" / "orbit.mp4",
        fps=10,
        max_frames=12,
        size=(320, 240),
        progress=lambda done, total: calls.append((done, total)),
    )
    assert movie.path.is_file() and movie.format == "mp4"
    assert movie.writer.startswith("ffmpeg")
    assert movie.frames == len(movie.times) <= 12
    assert movie.times[0] == traj.times[0] and movie.times[-1] == traj.t_final
    assert calls == [(i, movie.frames) for i in range(1, movie.frames + 1)]
    frames = _ffmpeg_frames(movie.path)
    assert frames.shape == (movie.frames, 240, 320, 3)
    assert movie.size == (320, 240)
    assert not np.array_equal(frames[0], frames[-1])
    # the predicted orbit is drawn: the run sits on the equilibrium it started from
    assert movie.orbit is not None and movie.orbit.key == eq.key


def test_gif_decodes_too(near_orbit, tmp_path):
    iio = require_module("imageio.v3", "imageio is not installed")

    traj, _ = near_orbit
    movie = A.animate(traj, tmp_path / "orbit.gif", fps=8, max_frames=7, trail=None)
    assert movie.format == "gif" and movie.writer == "Pillow" and movie.size == (480, 480)
    frames = iio.imread(movie.path, index=None)
    assert frames.shape[:3] == (movie.frames, 480, 480)
    assert not np.array_equal(frames[0], frames[-1])  # the agents move and the clock runs


def test_from_a_netcdf_file_and_without_an_orbit(spiral, tmp_path):
    from beaconpursuit.files.store import write_netcdf

    nc = write_netcdf(spiral, tmp_path / "spiral.nc")
    movie = A.animate(nc, tmp_path / "spiral.gif", max_frames=5, size=(128, 128), trail=0)
    assert movie.frames == 5 and movie.orbit is None  # a spiral reaches no circling orbit


def test_without_the_video_extra_gif_still_works_and_mp4_says_why(
    near_orbit, tmp_path, monkeypatch
):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import now fails
    assert A.video_available() is False
    assert A.movie_suffix() == ".gif"
    traj, _ = near_orbit
    with pytest.raises(A.VideoUnavailableError, match=r"beaconpursuit\[video\]") as info:
        A.animate(traj, tmp_path / "orbit.mp4", max_frames=3)
    assert isinstance(info.value, BeaconPursuitError) and isinstance(info.value, ImportError)
    assert not (tmp_path / "orbit.mp4").exists()
    movie = A.animate(traj, tmp_path / "orbit.gif", max_frames=3, size=(96, 96))
    assert movie.frames == 3


def test_with_the_video_extra_mp4_is_the_default():
    require_module("imageio_ffmpeg", "the [video] extra is not installed")
    assert A.video_available() is True  # the test extras install imageio-ffmpeg
    assert A.movie_suffix() == ".mp4"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"out": "movie.avi"}, "movie format must be one of mp4, gif"),
        ({"format": "webm"}, "movie format must be one of"),
        ({"fps": 0}, "`fps` must be"),
        ({"trail": -1.0}, "`trail` must be"),
        ({"max_frames": 0}, "`max_frames` must be"),
        ({"size": (101, 100)}, "`size` must be even"),
        ({"progress": 3}, "`progress` must be callable"),
    ],
)
def test_bad_options_are_typed_errors(near_orbit, tmp_path, kwargs, match):
    traj, _ = near_orbit
    out = tmp_path / kwargs.pop("out", "movie.gif")
    with pytest.raises(InvalidParameterError, match=match):
        A.animate(traj, out, **kwargs)


def test_not_a_trajectory(tmp_path):
    with pytest.raises(InvalidParameterError, match="must be a Trajectory or the path"):
        A.animate(42, tmp_path / "x.gif")


def test_renders_without_a_display_or_pyplot(tmp_path):
    code = (
        "import os, sys\n"
        "os.environ.pop('DISPLAY', None); os.environ.pop('MPLBACKEND', None)\n"
        "import numpy as np\n"
        "from beaconpursuit.params import PursuitParams\n"
        "from beaconpursuit.simulation.trajectory import Trajectory\n"
        "from beaconpursuit.views.animate import animate\n"
        "p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.2)\n"
        "t = np.linspace(0, 1, 4)\n"
        "s = np.stack([np.stack([np.cos(t + k * np.pi), np.sin(t + k * np.pi), t + k * np.pi "
        "+ np.pi / 2], -1) for k in (0, 1)], 1)\n"
        f"m = animate(Trajectory(t, s, p, 'success'), r'{tmp_path / 'm.gif'}', size=(96, 96))\n"
        "print(m.frames, 'matplotlib.pyplot' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["4", "False"]


def test_an_ffmpeg_failure_is_a_typed_error(near_orbit, tmp_path, monkeypatch):
    monkeypatch.setattr(A, "_ffmpeg_exe", lambda: sys.executable)  # not ffmpeg: it fails
    traj, _ = near_orbit
    with pytest.raises(A.MovieError, match="ffmpeg could not write") as info:
        A.animate(traj, tmp_path / "x.mp4", max_frames=2, size=(64, 64))
    assert isinstance(info.value, BeaconPursuitError) and isinstance(info.value, RuntimeError)
