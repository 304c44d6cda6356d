"""The paper on the command line: `figure`, `reproduce`, `report`, `animate`, `run --animate`.

Also the bare `beaconpursuit` (no arguments): its help on stdout, exit status 0.
"""

from __future__ import annotations

import gc
import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli import paper as P
from beaconpursuit.views import animate as A
from beaconpursuit.views import figures as F
from beaconpursuit.views import report as R
from optional import require_module
from scenarios import small_scenario

ROOT = Path(__file__).resolve().parents[2]

SMALL = small_scenario(t_end=2.0, dt=0.02, save_every=5, png=False)


@pytest.fixture
def runner():
    return CliRunner()


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


@pytest.fixture
def result_nc(runner, small, tmp_path):
    """A NetCDF result file of `beaconpursuit run` (21 saved times)."""
    out = tmp_path / "run"
    result = runner.invoke(cli, ["run", str(small), "--out", str(out), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    return out / "small.nc"


@pytest.fixture
def built(monkeypatch):
    """The FigureResult each `figure` command builds, caught on its way out."""
    results = []
    build = F.build_figure

    def catch(name, **kwargs):
        results.append(build(name, **kwargs))
        return results[-1]

    monkeypatch.setattr(F, "build_figure", catch)
    return results


@pytest.fixture
def no_video(monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # the [video] extra is missing
    assert not A.video_available()


def one_error_line(result, *words):
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for word in words:
        assert word in lines[0], lines[0]


def _frames(path):
    """Every frame of a movie as imageio decodes it: shape (frames, h, w, 3)."""
    iio = require_module("imageio.v3", "imageio is not installed")
    if path.suffix == ".gif":
        return iio.imread(path, index=None)
    require_module("imageio_ffmpeg", "the [video] extra is not installed")
    # imageio-ffmpeg's reader can leave ffmpeg's pipes to the garbage collector (a
    # ResourceWarning under the strict filters); collect them inside the filter.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        frames = iio.imread(path, index=None, plugin="FFMPEG")
        gc.collect()
    return frames


def _frame_count(stdout):
    """The frame count that `animate` and `run --animate` print."""
    line = next(line for line in stdout.splitlines() if " frames of t = " in line)
    return int(line.split()[0])


# -- the command line's static tables ------------------------------------------------------------


def test_static_names_equal_the_registries():
    # --help must not import matplotlib, so the cli keeps its own copies of these
    assert F.figure_names() == P._FIGURE_NAMES
    assert P._FIGURE_FORMATS == F.FIGURE_FORMATS
    assert P._MOVIE_FORMATS == A.MOVIE_FORMATS


def test_bare_command_prints_the_help_and_exits_0(runner):
    result = runner.invoke(cli, [])
    assert result.exit_code == EXIT_OK
    assert result.stderr == ""
    assert result.stdout == runner.invoke(cli, ["--help"]).stdout
    assert result.stdout.startswith("Usage: ") and "Commands:" in result.stdout
    proc = subprocess.run(
        [sys.executable, "-m", "beaconpursuit"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.startswith("Usage: ") and "Commands:" in proc.stdout


def test_help_lists_the_commands_and_the_figures(runner):
    text = runner.invoke(cli, ["--help"]).stdout
    for name in ("figure", "reproduce", "report", "animate"):
        assert name in text
    text = runner.invoke(cli, ["figure", "--help"]).stdout
    for name in F.figure_names():
        assert name in text
    assert "--animate [FILE]" in runner.invoke(cli, ["run", "--help"]).stdout


# -- figure ---------------------------------------------------------------------------------------


def test_figure_prints_every_number_beside_its_meaning(runner, built, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(cli, ["figure", "binary-tree"])
    assert result.exit_code == EXIT_OK, result.output
    assert result.stderr == ""
    (fig,) = built
    assert (tmp_path / "binary-tree.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = result.stdout
    assert "wrote figure: binary-tree.png" in text and "binary-tree (Figure 3)" in text
    assert len(fig.numbers) > 10
    for key, value in fig.numbers.items():
        assert key in text
        # the table may wrap a long value or meaning over lines, never inside a word
        for word in F.format_value(value).split() + fig.meanings[key].split():
            assert word in text, (key, word)
    assert fig.numbers["equilibria"] == fig.numbers["find_equilibria"] == 22


def test_figure_json_holds_the_numbers_of_the_figure(runner, built, tmp_path):
    out = tmp_path / "sub" / "portrait"
    args = ["figure", "phase-portrait", "--out", str(out), "--format", "svg", "--json"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    (fig,) = built
    document = json.loads(result.stdout)
    assert document == {**fig.to_dict(), "file": f"{out}.svg"}
    assert "<svg" in Path(document["file"]).read_text()
    assert document["numbers"]["asymptote_over_pi"] == pytest.approx(5 / 6)
    assert document["numbers"]["kappa1_deviation"] < 1e-6


def test_figure_of_a_run(runner, built, tmp_path):
    result = runner.invoke(cli, ["figure", "circling", "--out", str(tmp_path / "c.pdf"), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    document = json.loads(result.stdout)
    (fig,) = built
    assert document["numbers"] == fig.to_dict()["numbers"]
    assert document["label"] == "fig:circling" and document["file"] == str(tmp_path / "c.pdf")
    assert (tmp_path / "c.pdf").read_bytes()[:5] == b"%PDF-"
    numbers = document["numbers"]
    assert numbers["reached"] is True
    assert numbers["predicted_radius"] == pytest.approx(1.129096775, abs=1e-9)
    assert abs(numbers["simulated_radius"] - numbers["predicted_radius"]) < 1e-6


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["figure", "circlin"], "'circlin' is not one of 'circling'"),
        (["figure"], "Missing argument 'NAME'"),
        (["figure", "binary-tree", "--format", "tif"], "'tif' is not one of 'png', 'svg'"),
        (["figure", "binary-tree", "--out", "x.tif"], "--out must end in .png, .svg, .pdf"),
        (["figure", "binary-tree", "--out", "x.png", "--format", "svg"], "disagrees"),
        (["figure", "binary-tree", "--out", "blocker/x.png"], "cannot write the figure"),
    ],
)
def test_figure_bad_requests(runner, tmp_path, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "blocker").write_text("")
    one_error_line(runner.invoke(cli, args), words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker"]


# -- reproduce and report -------------------------------------------------------------------------


def test_reproduce_writes_and_lists_every_file(runner, tmp_path):
    out = tmp_path / "paper"
    result = runner.invoke(cli, ["reproduce", "--out", str(out)])
    assert result.exit_code == EXIT_OK, result.output
    assert result.stderr == ""
    lines = result.stdout.splitlines()
    written = [Path(line.split(": ", 1)[1]) for line in lines if line.startswith("wrote ")]
    assert written == [out / "figures" / f"{n}.png" for n in F.figure_names()] + [
        out / name for name in R.REPORT_FILES
    ]
    assert all(p.is_file() and p.stat().st_size > 0 for p in written)
    assert f"wrote report (HTML): {out / 'report.html'}" in lines
    claims = json.loads((out / "numbers.json").read_text())["claims"]
    assert f"claims: {len(claims)} of {len(claims)} agree with the simulation" in lines
    assert lines[-1].startswith(f"reproduced {len(F.figure_names())} figures in ")


def test_reproduce_drives_a_progress_bar_on_a_terminal(runner, tmp_path, monkeypatch):
    def fake(out_dir, *, progress=None, errata=None):
        out = Path(out_dir)
        out.mkdir(parents=True)
        for i in range(12):  # more steps than the bar expects: it must not overflow
            progress(f"step {i}")
        (out / "numbers.json").write_text(json.dumps({"claims": [{"title": "T", "agrees": 0}]}))
        return [out / "numbers.json"]

    monkeypatch.setattr(R, "reproduce", fake)
    monkeypatch.setenv("FORCE_COLOR", "1")  # rich draws as on a terminal
    result = runner.invoke(cli, ["reproduce", "--out", str(tmp_path / "p")])
    assert result.exit_code == EXIT_OK, result.output
    assert "reproducing: step 11" in result.stderr  # the bar, on stderr only
    assert result.stdout.splitlines()[:3] == [
        f"wrote numbers: {tmp_path / 'p' / 'numbers.json'}",
        "claims: 0 of 1 agree with the simulation",
        "  DISAGREES T",
    ]


def test_reproduce_bad_input(runner, tmp_path):
    one_error_line(runner.invoke(cli, ["reproduce"]), "Missing option '--out'")
    blocker = tmp_path / "file"
    blocker.write_text("")
    one_error_line(
        runner.invoke(cli, ["reproduce", "--out", str(blocker)]), "cannot write the report"
    )


def test_report_of_a_shipped_scenario_and_of_a_file(runner, small, tmp_path, monkeypatch):
    result = runner.invoke(cli, ["report", "spiral", "--out", str(tmp_path / "r")])
    assert result.exit_code == EXIT_OK, result.output
    names = ["spiral.png", "spiral-report.md", "spiral-report.html"]
    assert result.stdout.splitlines() == [
        f"wrote figure: {tmp_path / 'r' / names[0]}",
        f"wrote report (Markdown): {tmp_path / 'r' / names[1]}",
        f"wrote report (HTML): {tmp_path / 'r' / names[2]}",
    ]
    assert "Pure-shape manifolds" in (tmp_path / "r" / names[1]).read_text()
    monkeypatch.chdir(tmp_path)  # default folder: ./out/NAME, as for run
    result = runner.invoke(cli, ["report", str(small)])
    assert result.exit_code == EXIT_OK, result.output
    assert (tmp_path / "out" / "small" / "small-report.html").is_file()


def test_report_bad_input(runner, small, tmp_path):
    one_error_line(runner.invoke(cli, ["report", "nowhere.toml"]), "scenario file not found")
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("lam = 0.5", "lam = 1.5"))
    one_error_line(runner.invoke(cli, ["report", str(bad)]), "params.lam")
    blocker = tmp_path / "file"
    blocker.write_text("")
    one_error_line(
        runner.invoke(cli, ["report", str(small), "--out", str(blocker)]),
        "cannot write the report",
    )


# -- movies ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_animate_writes_a_movie_that_decodes(runner, result_nc, tmp_path, suffix):
    if suffix == ".mp4":
        require_module("imageio_ffmpeg", "the [video] extra is not installed")
    out = tmp_path / f"movie{suffix}"
    result = runner.invoke(
        cli, ["animate", str(result_nc), "--out", str(out), "--fps", "8", "--max-frames", "6"]
    )
    assert result.exit_code == EXIT_OK, result.output
    assert result.stderr == ""
    assert result.stdout.splitlines()[0] == f"wrote movie: {out}"
    frames = _frames(out)
    assert 0 < frames.shape[0] == _frame_count(result.stdout) <= 6
    assert "t = 0..2 at 8 fps" in result.stdout


def test_animate_default_name_and_progress_bar(runner, result_nc, monkeypatch):
    monkeypatch.setenv("FORCE_COLOR", "1")
    args = ["animate", str(result_nc), "--max-frames", "3", "--trail", "inf"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    movie = result_nc.with_suffix(A.movie_suffix())
    assert result.stdout.splitlines()[0] == f"wrote movie: {movie}" and movie.is_file()
    assert f"movie {movie.name}" in result.stderr and "3/3" in result.stderr


def test_animate_mp4_without_the_video_extra(runner, result_nc, tmp_path, no_video):
    out = tmp_path / "movie.mp4"
    one_error_line(
        runner.invoke(cli, ["animate", str(result_nc), "--out", str(out)]),
        "pip install 'beaconpursuit[video]'",
    )
    assert not out.exists()
    result = runner.invoke(cli, ["animate", str(result_nc), "--max-frames", "2"])
    assert result.exit_code == EXIT_OK, result.output
    assert result_nc.with_suffix(".gif").is_file()  # the default falls back to GIF


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--out", "movie.avi"], "--out must end in .mp4 or .gif, got 'movie.avi'"),
        (["--fps", "0"], "Invalid value for '--fps'"),
        (["--fps", "inf"], "--fps must be finite and > 0"),
        (["--trail", "-1"], "Invalid value for '--trail'"),
        (["--trail", "nan"], "--trail must be a duration >= 0 or inf"),
        (["--max-frames", "0"], "Invalid value for '--max-frames'"),
        (["--out", "blocker/movie.gif"], "cannot write the movie"),
    ],
)
def test_animate_bad_options(runner, result_nc, tmp_path, monkeypatch, extra, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "blocker").write_text("")
    one_error_line(runner.invoke(cli, ["animate", str(result_nc), *extra]), words)
    assert not list(tmp_path.glob("movie.*"))


def test_animate_bad_result_files(runner, small, tmp_path):
    one_error_line(
        runner.invoke(cli, ["animate", str(tmp_path / "none.nc")]), "result file not found"
    )
    one_error_line(
        runner.invoke(cli, ["animate", str(small), "--out", str(tmp_path / "m.gif")]),
        "cannot read",
        "as a NetCDF result file",
    )


def test_run_animate_default_movie(runner, small, tmp_path):
    out = tmp_path / "res"
    result = runner.invoke(cli, ["run", str(small), "--out", str(out), "--animate", "--json"])
    assert result.exit_code == EXIT_OK, result.output
    movie = out / f"small{A.movie_suffix()}"
    assert json.loads(result.stdout)["files"] == {
        "netcdf": str(out / "small.nc"),
        "movie": str(movie),
    }
    assert _frames(movie).shape[0] == 21  # 21 saved times, all under max_frames


def test_run_animate_to_a_file(runner, small, tmp_path):
    movie = tmp_path / "clip.gif"
    args = ["run", str(small), "--out", str(tmp_path), "--animate", str(movie)]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    assert f"wrote movie: {movie}" in result.stdout
    assert _frames(movie).shape[0] > 0


def test_run_animate_bad_movie_fails_before_the_run(runner, small, tmp_path, no_video):
    for movie, words in [("clip.webm", "--animate must end in .mp4 or .gif"),
                         ("clip.mp4", "pip install 'beaconpursuit[video]'")]:  # fmt: skip
        args = ["run", str(small), "--out", str(tmp_path), "--animate", str(tmp_path / movie)]
        one_error_line(runner.invoke(cli, args), words)
    assert list(tmp_path.iterdir()) == [small]  # nothing simulated, nothing written
    result = runner.invoke(cli, ["run", str(small), "--out", str(tmp_path), "--animate"])
    assert result.exit_code == EXIT_OK, result.output
    assert (tmp_path / "small.gif").is_file()
