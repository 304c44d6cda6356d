"""The explorer's page built in Python (no browser): inputs changed, models and panes read back.

What the page shows is checked against routes of its own: the equilibria against
:func:`find_equilibria` on the parameters the page reports, the motion against the positions'
distances to the beacon, the error line against what ``beaconpursuit validate`` prints for the
same scenario, the saved scenario against :func:`parse_scenario`. The served page is fetched
with urllib from a server on a free port in a thread.
"""

from __future__ import annotations

import asyncio
import dataclasses
import html
import math
import queue
import re
import threading
import urllib.request

import numpy as np
import pytest
from click.testing import CliRunner

from optional import require_module

pn = require_module("panel", "the explorer needs Panel (the [explore] extra)")

from beaconpursuit import find_equilibria  # noqa: E402
from beaconpursuit.cli import cli  # noqa: E402
from beaconpursuit.errors import MissingDependencyError  # noqa: E402
from beaconpursuit.files.scenario import parse_scenario  # noqa: E402
from beaconpursuit.views.explore import explore, inputs, page, plots, server, session  # noqa: E402

DATA = re.compile(r'data-([\w-]+)="([^"]*)"')
HOOKS = (
    *("n", "lam", "mu", "alpha0", "alpha-mode", "alpha", "alpha-list", "beacon"),
    *("beacon-radius", "beacon-speed", "graph", "graph-step", "seed", "t-end", "map-x"),
    *("map-y", "map-m", "preset", "map", "motion", "shape", "shape-var", "portrait"),
    "equilibria",
    *("status", "error", "params", "save-scenario", "save-picture", "copy-command", "command"),
)
"""The contract's CSS hooks, ``bp-NAME``."""


def attributes(text: str) -> dict[str, str]:
    """The data-* attributes of the first element of an HTML fragment."""
    return {k: html.unescape(v) for k, v in DATA.findall(text.split(">", 1)[0])}


def table_rows(text: str) -> list[dict[str, str]]:
    """The data-* attributes of each equilibrium row of the bp-equilibria table."""
    return [attributes(row) for row in re.findall(r'<tr class="bp-equilibrium"[^>]*>', text)]


@pytest.fixture(scope="module")
def figure2():
    """One page at Figure 2's parameters, read but not changed."""
    return explore(play=False).explorer


@pytest.fixture
def fresh():
    """A page of its own, for tests that change it."""
    return explore(play=False).explorer


def test_every_hook_of_the_contract_is_on_the_page(figure2):
    # Panel's objects, and the Bokeh models that Bokeh panes show as they are
    shown = [*figure2.view.select(), *(p.object for p in figure2.view.select(pn.pane.Bokeh))]
    classes = {c for obj in shown for c in getattr(obj, "css_classes", ())}
    assert {f"bp-{name}" for name in HOOKS} <= classes


def test_figure2_settles_on_the_predicted_radius(figure2):
    status = attributes(figure2.status.text)
    assert status["status"] == "success"
    settled, predicted = float(status["settled-radius"]), float(status["predicted-radius"])
    # Theorem 1 by the library's other route, at the parameters the page reports
    eq = {(e.direction, e.m): e.rho_b for e in find_equilibria(session.scenario_of(
        figure2.setting).params)}  # fmt: skip
    assert predicted == pytest.approx(eq[(1, 2)], rel=1e-12)
    assert predicted == pytest.approx(1.129097, abs=5e-7)
    assert settled == pytest.approx(predicted, abs=1e-5)
    # the last frame drawn in the shape plot is the agents' distance to the beacon
    motion = figure2.motion
    end = np.hypot(*(motion.positions[-1] - motion.beacon[-1, 0]).T)
    assert np.asarray(figure2.sources["shape"].data["ys"])[:, -1] == pytest.approx(end)
    assert end.mean() == pytest.approx(settled, rel=1e-9)
    assert "settled on ccw m = 2" in figure2.status.text


def test_the_time_plot_shows_the_chosen_shape_variable_and_its_equilibrium(fresh):
    eq = {(e.direction, e.m): e for e in find_equilibria(session.scenario_of(
        fresh.setting).params)}[(1, 2)]  # fmt: skip
    fresh.shape_variable.value = "rho_i"
    motion, data = fresh.motion, fresh.sources["shape"].data
    assert np.asarray(data["ys"]) == pytest.approx(motion.shape[..., 0].T)
    # the dashed levels: the distinct rho_i of Theorem 1's equilibrium (three alpha groups)
    levels = sorted(y[0] for y in fresh.sources["levels"].data["ys"])
    assert levels == pytest.approx(sorted(set(np.round(eq.rho, 12))), abs=1e-12)
    assert len(levels) == 3 and "rho_i" in fresh.figures["shape"].title.text
    # each agent's last rho_i lies on its group's level
    assert motion.shape[-1, :, 0] == pytest.approx(eq.rho, abs=1e-6)
    # the choice stays across a change of the parameters
    fresh.inputs["alpha0"].value = 0.7
    assert np.asarray(fresh.sources["shape"].data["ys"]) == pytest.approx(
        fresh.motion.shape[..., 0].T
    )


def test_the_equilibrium_table_is_theorem_1s(figure2):
    rows = table_rows(figure2.equilibria.text)
    found = find_equilibria(session.scenario_of(figure2.setting).params)
    expected = sorted((("ccw" if e.direction > 0 else "cw"), e.m, e.rho_b) for e in found)
    shown = sorted((r["direction"], int(r["m"]), float(r["rho-b"])) for r in rows)
    assert [s[:2] for s in shown] == [e[:2] for e in expected]
    assert [s[2] for s in shown] == pytest.approx([e[2] for e in expected], rel=1e-12)
    by_m = {(r["direction"], int(r["m"])): r["verdict"] for r in rows}
    assert by_m[("ccw", 2)] == "stable"  # Figure 2's circle


def test_the_map_shows_the_settled_m_with_the_point(figure2):
    data = figure2.sources["map"].data
    image = np.asarray(data["image"][0])
    assert image.shape == (61, 81) and set(np.unique(image)) <= {-2, -1, 0, 1}
    assert figure2.map_data.m == 2
    point = figure2.sources["point"].data
    assert point["x"] == [pytest.approx(np.mean(figure2.setting.alpha))]
    assert point["y"] == [pytest.approx(math.pi / 4)]
    # the image covers the grid's cells: first and last points at cell centres
    assert data["x"][0] + 0.5 * data["dw"][0] == pytest.approx(0.0, abs=1e-12)
    # per-agent alpha_i: the map is that of their mean, and the page says so
    assert figure2.map_note.text == html.escape(figure2.map_data.note) != ""


def test_a_change_updates_the_sources_in_place(fresh):
    sources = {k: (v, dict(v.data)) for k, v in fresh.sources.items()}
    figures = dict(fresh.figures)
    before = attributes(fresh.status.text)
    fresh.inputs["lam"].value = 0.6
    assert fresh.figures == figures
    assert all(fresh.sources[k] is v for k, (v, _) in sources.items())
    after = attributes(fresh.status.text)
    expected = {(e.direction, e.m): e.rho_b for e in find_equilibria(session.scenario_of(
        dataclasses.replace(fresh.setting, lam=0.6)).params)}  # fmt: skip
    assert float(after["predicted-radius"]) == pytest.approx(expected[(1, 2)], rel=1e-12)
    assert after["predicted-radius"] != before["predicted-radius"]
    assert float(attributes(fresh.params.text)["lam"]) == 0.6
    rows = table_rows(fresh.equilibria.text)
    assert float(rows[1]["rho-b"]) == pytest.approx(expected[(1, 2)], rel=1e-12)
    assert fresh.command.value == session.command_text(fresh.setting)
    assert fresh.frame == 0  # the playback restarts


def test_a_map_tap_moves_the_mapped_parameters(fresh):
    from bokeh.events import Tap

    fresh.inputs["alpha-mode"].value = inputs.MODE_COMMON
    fresh.inputs["alpha"].value = 0.4
    stability = fresh.figures["map"]
    stability._trigger_event(Tap(stability, x=0.3, y=0.6))
    params = attributes(fresh.params.text)
    assert float(params["alpha"]) == 0.3 and float(params["alpha0"]) == 0.6
    assert fresh.inputs["alpha"].value == 0.3 and fresh.inputs["alpha0"].value == 0.6
    assert fresh.sources["point"].data == {"x": [0.3], "y": [0.6]}
    assert fresh.setting.alpha == 0.3 and fresh.setting.alpha0 == 0.6
    # the other axes: lam and mu
    fresh.inputs["map-x"].value, fresh.inputs["map-y"].value = "lam", "mu"
    fresh.tapped(0.25, 1.5)
    params = attributes(fresh.params.text)
    assert (float(params["lam"]), float(params["mu"])) == (0.25, 1.5)
    assert float(params["alpha0"]) == 0.6
    assert fresh.figures["map"].xaxis[0].axis_label == "lam"


def test_a_tap_with_per_agent_alpha_keeps_the_pattern(fresh):
    alpha = np.array(fresh.setting.alpha)
    fresh.tapped(0.2, 0.5)
    moved = np.array([float(a) for a in attributes(fresh.params.text)["alpha"].split(",")])
    assert moved.mean() == pytest.approx(0.2)
    assert moved - moved.mean() == pytest.approx(alpha - alpha.mean())


def test_a_bad_alpha_list_shows_the_command_lines_message(fresh, tmp_path):
    shown = {k: dict(v.data) for k, v in fresh.sources.items()}
    status = fresh.status.text
    fresh.inputs["alpha-list"].value = "0.1, 0.2"
    line = re.sub(r"<[^>]+>", "", html.unescape(fresh.error.text))
    # the command line's line for the same scenario
    text = session.scenario_toml(fresh.setting).replace(
        re.search(r"alpha = \[[^\]]*\]", session.scenario_toml(fresh.setting)).group(0),
        "alpha = [0.1, 0.2]",
    )
    scenario = tmp_path / "bad.toml"
    scenario.write_text(text)
    result = CliRunner().invoke(cli, ["validate", str(scenario)])
    assert result.exit_code == 2
    assert f"error: {line}" == result.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    # the last good picture stays
    assert fresh.status.text == status
    for name, data in shown.items():
        assert fresh.sources[name].data.keys() == data.keys()
        for key, value in data.items():
            assert np.array_equal(
                np.asarray(fresh.sources[name].data[key], dtype=object),
                np.asarray(value, dtype=object),
            ), (name, key)
    # a good value again clears the line
    fresh.inputs["alpha-list"].value = "pi/6 x5, pi/8 x5"
    assert fresh.error.text == ""
    assert attributes(fresh.params.text)["alpha"].split(",")[0] == repr(math.pi / 6)


def test_a_value_the_scenario_refuses_is_one_line(fresh):
    fresh.inputs["t-end"].value = -5.0
    assert fresh.error.text.count("bp-error-line") == 1
    assert "t_end" in fresh.error.text or "time" in fresh.error.text
    assert fresh.setting.t_end == 150.0


def test_playback_plays_the_motions_frames(fresh):
    motion = fresh.motion
    for _ in range(3):
        fresh.tick()
    assert fresh.frame == 3
    agents = fresh.sources["agents"].data
    assert np.asarray(agents["x"]) == pytest.approx(motion.positions[3, :, 0])
    assert np.asarray(agents["angle"]) == pytest.approx(motion.headings[3] - math.pi / 2)
    assert fresh.now.location == motion.times[0]  # the time marker moves now and then
    for _ in range(plots.MARKER_EVERY - 3):
        fresh.tick()
    assert fresh.now.location == motion.times[plots.MARKER_EVERY]
    fresh.frame = 0
    fresh.tick()
    fresh.tick()
    fresh.tick()
    n = motion.positions.shape[1]
    trails = fresh.sources["trails"].data
    assert len(trails["x1"]) == 3 * n  # a segment per agent and frame
    fresh.frame = 250  # a jump: the whole trail drawn again
    fresh.tick()
    for _ in range(5):  # then a segment per agent and frame, the oldest dropped
        fresh.tick()
    trails = fresh.sources["trails"].data
    assert len(trails["x1"]) == plots.TRAIL_FRAMES * n
    ends = np.column_stack([trails["x1"], trails["y1"]]).reshape(plots.TRAIL_FRAMES, n, 2)
    starts = np.column_stack([trails["x0"], trails["y0"]]).reshape(plots.TRAIL_FRAMES, n, 2)
    assert ends == pytest.approx(motion.positions[257 - plots.TRAIL_FRAMES : 257])
    assert starts == pytest.approx(motion.positions[256 - plots.TRAIL_FRAMES : 256])
    fresh.frame = len(motion.times) - 1
    fresh.tick()
    assert fresh.frame == 0  # round again


def test_the_predicted_circle_is_drawn_about_the_beacon(figure2):
    circles = figure2.sources["circles"].data
    kinds = dict(zip(circles["kind"], circles["radius"], strict=True))
    assert kinds["predicted"] == pytest.approx(figure2.motion.predicted_radius)
    stable = sorted(circles["radius"])
    assert stable == pytest.approx(sorted(figure2.theory.expected))


def test_a_preset_sets_every_input(fresh):
    fresh.inputs["preset"].value = "Figure 4"
    wanted = session.preset("Figure 4")
    assert fresh.setting == dataclasses.replace(wanted, map_m=fresh.setting.map_m)
    assert fresh.inputs["n"].value == 3
    # n = 3: the phase portrait, its direction field along the reduced flow
    portrait = session.portrait_of(fresh.setting).data
    xs, ys = fresh.sources["portrait"].data["xs"], fresh.sources["portrait"].data["ys"]
    assert len(xs) > 100
    start = (xs[0][0], ys[0][0])
    i, j = list(portrait.rho1).index(start[1]), list(portrait.kappa1).index(start[0])
    direction = np.array([xs[0][1] - xs[0][0], ys[0][1] - ys[0][0]])
    field = np.array([portrait.d_kappa1[i, j], portrait.d_rho1[i, j]])
    assert direction @ field > 0 and np.all(np.sign(direction) == np.sign(field))
    assert "M_" in fresh.figures["portrait"].title.text
    # the run drawn on it: agent 1's bearing to agent 2 and their distance, at every step saved
    run = fresh.sources["portrait-run"].data
    shown = np.asarray(run["y"], dtype=float)
    positions = fresh.motion.trajectory.states[..., :2]
    distance = np.hypot(*(positions[:, 1] - positions[:, 0]).T)
    assert shown[np.isfinite(shown)] == pytest.approx(distance, rel=1e-9)


def test_a_new_n_keeps_the_alpha_pattern(fresh):
    fresh.inputs["n"].value = 20
    assert fresh.inputs["alpha-list"].value == "pi/6 x6, pi/7 x6, pi/8 x8"
    assert fresh.error.text == ""
    assert fresh.motion.positions.shape[1] == 20
    assert len(attributes(fresh.params.text)["alpha"].split(",")) == 20


def test_the_buttons_give_the_scenario_the_picture_and_the_command(fresh):
    fresh.inputs["lam"].value = 0.4
    text = fresh.save_scenario.callback().getvalue()
    scenario = parse_scenario(text)
    assert scenario.params.lam == 0.4 and scenario.params.n == 10
    assert scenario.params.alpha == pytest.approx(np.array(fresh.setting.alpha))
    assert fresh.save_scenario.filename == "explore.toml"
    png = fresh.save_picture.callback().getvalue()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert fresh.save_picture.filename == "explore.png"
    assert fresh.command.value == session.command_text(fresh.setting)
    assert "beaconpursuit run explore.toml" in fresh.command.value
    assert fresh.command.disabled  # shown, not edited


def test_the_app_displays_inline_in_jupyter():
    view = explore(play=False)
    assert pn.extension._loaded
    # the cell's console output needs IPython; the page's own output does not
    with pn.config.set(console_output="disable"):
        bundle, _ = view._repr_mimebundle_()
    assert "text/html" in bundle
    assert "application/vnd.holoviews_exec.v0+json" in bundle


def test_explore_takes_a_scenario():
    from beaconpursuit.views.figures.scenarios import shipped_scenario

    view = explore(scenario=shipped_scenario("spiral"), play=False)
    assert view.explorer.setting.n == 3
    with pytest.raises(ValueError, match="not both"):
        explore(session.Setting(), scenario=shipped_scenario("spiral"), play=False)


def test_without_panel_the_page_says_how_to_install_it(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_panel(name, *args, **kwargs):
        if name.split(".")[0] in ("panel", "bokeh"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_panel)
    with pytest.raises(MissingDependencyError, match=re.escape(page.INSTALL_HINT)):
        explore()


def test_loopback_and_the_warning():
    assert server.exposure_warning("127.0.0.1") is None
    assert server.exposure_warning("localhost") is None
    assert server.exposure_warning("::1") is None
    line = server.exposure_warning("0.0.0.0")
    assert line is not None and "\n" not in line and "0.0.0.0" in line


def test_the_served_page_is_the_bokeh_document():
    # The server gets an event loop of its own in its thread: the main thread's loop may be
    # another library's (Playwright's, when the browser tests ran first).
    started: queue.Queue = queue.Queue()

    def run() -> None:
        asyncio.set_event_loop(asyncio.new_event_loop())
        bound = server.start(lambda: explore(play=False))
        bound.start()
        started.put(bound)
        bound.io_loop.start()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    bound = started.get(timeout=60)
    url = server.url_of(bound, "127.0.0.1")
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+", url) and bound.port > 0
    try:
        with urllib.request.urlopen(url + "/", timeout=120) as response:
            status, body = response.status, response.read().decode()
    finally:
        bound.io_loop.add_callback(bound.io_loop.stop)
        thread.join(timeout=30)
        bound.stop()
    assert status == 200
    assert "<title>beaconpursuit explorer</title>" in body
    # bound to the loopback address; the websocket takes the page's own origin only
    assert bound.address == "127.0.0.1"
    port = bound.port
    assert bound._tornado.websocket_origins == {f"127.0.0.1:{port}", f"localhost:{port}"}
    assert "static/js/bokeh.min.js" in body and "docs_json" in body


def test_a_busy_port_is_an_os_error():
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        with pytest.raises(OSError, match="in use"):
            server.start(lambda: None, port=busy.getsockname()[1])


def test_a_closed_tab_is_no_error_on_the_console():
    from tornado.websocket import WebSocketClosedError

    class Loop:
        def __init__(self):
            self.reported = []

        def default_exception_handler(self, context):
            self.reported.append(context)

    loop = Loop()
    server._closed_tabs_quiet(loop, {"exception": WebSocketClosedError()})
    assert loop.reported == []
    other = {"exception": RuntimeError("a real one")}
    server._closed_tabs_quiet(loop, other)
    assert loop.reported == [other]


def test_the_map_axes_swap_rather_than_coincide(fresh):
    fresh.inputs["map-x"].value = "alpha0"
    assert (fresh.inputs["map-x"].value, fresh.inputs["map-y"].value) == ("alpha0", "alpha")
    assert fresh.error.text == ""
    assert (fresh.map_data.x_name, fresh.map_data.y_name) == ("alpha0", "alpha")
    assert fresh.map_data.x[0] == session.MAP_RANGES["alpha0"][0]


def test_an_unexpected_failure_is_one_line_on_the_page(fresh, monkeypatch):
    def broken(setting, **options):
        raise RuntimeError("first line\nsecond line")

    monkeypatch.setattr(session, "map_of", broken)
    status = fresh.status.text
    fresh.inputs["lam"].value = 0.45
    assert "unexpected error (RuntimeError): first line</span>" in fresh.error.text
    assert "second" not in fresh.error.text and fresh.status.text == status
