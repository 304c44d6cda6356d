"""The paper's figures by name: each builds headless and shows the numbers the theory gives."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.views import figures as F
from beaconpursuit.views.figures import SHIPPED_SCENARIOS, shipped_scenario
from beaconpursuit.views.figures.scenarios import display_source, run_scenario

ROOT = Path(__file__).resolve().parents[2]
NAMES = (
    "circling",
    "shape-variables",
    "binary-tree",
    "pure-shape-trajectories",
    "phase-portrait",
    "stability-map",
)


@pytest.fixture(scope="module")
def runs():
    """One run of each shipped scenario for the whole module."""
    return {name: run_scenario(shipped_scenario(name)) for name in ("circling", "spiral")}


@pytest.fixture(scope="module")
def built(runs):
    out = {}
    for name, spec in F.FIGURES.items():
        traj = runs[spec.scenario] if spec.uses_run else None
        out[name] = F.build_figure(name, trajectory=traj)
    return out


def test_backend_is_headless():
    assert matplotlib.get_backend().lower() == "agg"


def test_registry_holds_the_paper_figures():
    assert F.figure_names() == NAMES
    labels = {name: spec.label for name, spec in F.FIGURES.items()}
    assert labels["circling"] == "fig:circling"
    assert labels["binary-tree"] == "fig:tree_1"
    assert labels["pure-shape-trajectories"] == "fig:pureShapeTrajectories"
    assert labels["phase-portrait"] == "fig:phasePortrait"
    with pytest.raises(TypeError):
        F.FIGURES["new"] = F.FIGURES["circling"]  # read-only registry


def test_shipped_copies_equal_the_example_files():
    for name, text in SHIPPED_SCENARIOS.items():
        assert (ROOT / "examples" / f"{name}.toml").read_text(encoding="utf-8") == text
    # From a checkout the example file itself is read; an installed wheel uses its copy.
    from beaconpursuit.views.figures.scenarios import source_root

    expected = "examples/circling.toml" if source_root() else "beaconpursuit:circling.toml"
    assert display_source(shipped_scenario("circling")) == expected


@pytest.mark.parametrize("name", NAMES)
def test_every_figure_builds_and_reports_its_numbers(built, name):
    result = built[name]
    assert isinstance(result, F.FigureResult)
    assert result.name == name and result.label == F.FIGURES[name].label
    assert isinstance(result.figure, Figure) and result.figure.axes
    assert result.numbers and set(result.numbers) == set(result.meanings)
    with pytest.raises(TypeError):
        result.numbers["extra"] = 1  # read-only
    lines = result.number_lines()
    assert len(lines) == len(result.numbers)
    json.dumps(result.to_dict())  # JSON-ready
    buffer = io.BytesIO()
    result.figure.savefig(buffer, format="png")
    assert buffer.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"


def test_circling_draws_the_radius_of_find_equilibria(built, runs):
    from beaconpursuit.theory.equilibria import find_equilibria, identify_equilibrium

    result = built["circling"]
    nums = result.numbers
    traj = runs["circling"]
    listed = {eq.label: eq for eq in find_equilibria(traj.params)}
    eq = listed[nums["equilibrium"]]
    assert nums["predicted_radius"] == eq.rho_b
    assert nums["predicted_rho"] == tuple(float(r) for r in eq.rho)
    assert nums["m"] == eq.m == 2 and nums["direction"] == 1
    # Independently: the final state is on that equilibrium, at that radius.
    match = identify_equilibrium(traj.final_state, traj.params)
    assert match.matched and match.equilibrium.key == eq.key
    assert nums["simulated_radius"] == pytest.approx(traj.beacon_distances()[-1].mean(), abs=0)
    assert abs(nums["simulated_radius"] - eq.rho_b) < 1e-8
    assert nums["radius_error"] < 1e-6 and nums["reached"] is True
    assert 80.0 < nums["settle_time"] < 110.0  # the scenario file says t ~ 97
    assert nums["simulated_angular_speed"] == pytest.approx(eq.angular_speed, rel=1e-6)
    # What is drawn is that number.
    circles = [
        p for ax in result.figure.axes for p in ax.patches if p.get_gid() == "theorem1-orbit"
    ]
    assert len(circles) == 1 and isinstance(circles[0], Circle)
    assert circles[0].get_radius() == eq.rho_b
    assert tuple(circles[0].center) == tuple(traj.params.beacon)
    lines = [
        ln for ax in result.figure.axes for ln in ax.lines if ln.get_gid() == "theorem1-radius"
    ]
    assert len(lines) == 1 and set(lines[0].get_ydata()) == {eq.rho_b}


def test_shape_variables_mark_the_equilibrium_values(built):
    from beaconpursuit.theory.equilibria import find_equilibria

    result = built["shape-variables"]
    nums = result.numbers
    p = shipped_scenario("circling").params
    eq = {e.label: e for e in find_equilibria(p)}[nums["equilibrium"]]
    assert nums["rho_equilibrium"] == pytest.approx(sorted(set(np.round(eq.rho, 12))), rel=1e-9)
    assert nums["rho_b_equilibrium"] == (eq.rho_b,)
    assert nums["kappa_b_equilibrium"] == pytest.approx((math.pi / 2,))
    theta = {float(v) for v in np.round(eq.shape[:, 2], 9)}
    assert {round(v, 9) for v in nums["theta_equilibrium"]} == theta
    for key in ("rho", "rho_b", "kappa", "theta", "kappa_b"):
        assert nums[f"{key}_error"] < 1e-8
        drawn = [
            ln
            for ax in result.figure.axes
            for ln in ax.lines
            if ln.get_gid() == f"equilibrium-{key}"
        ]
        assert sorted(float(ln.get_ydata()[0]) for ln in drawn) == list(nums[f"{key}_equilibrium"])


@pytest.mark.parametrize("n", [3, 4, 5])
def test_binary_tree_marks_every_equilibrium_of_theorem1(n):
    from beaconpursuit.theory.equilibria import find_equilibria, leftmost_equilibria
    from beaconpursuit.views.figures import solution_tree, tree_params

    result = F.build_figure("binary-tree", n=n)
    params = tree_params(None, n)
    every = find_equilibria(params, branch="all")
    leaves = solution_tree(params)
    assert len(leaves) == 2 ** (n - 1) == result.numbers["leaves"]
    assert all(leaf.sigma[0] == 1 for leaf in leaves)
    on_tree = {label for leaf in leaves for _, _, label, _ in leaf.equilibria}
    assert on_tree == {eq.label for eq in every}
    assert result.numbers["equilibria"] == result.numbers["find_equilibria"] == len(every)
    # The leftmost branch carries the leftmost equilibria with their own m.
    top = leaves[0]
    assert top.sigma == (1,) * n
    assert sorted((d, m) for d, m, _, _ in top.equilibria) == sorted(
        (eq.direction, eq.m) for eq in leftmost_equilibria(params)
    )
    marked = sum(leaf.gives_equilibrium for leaf in leaves)
    assert result.numbers["leaves_with_equilibria"] == marked
    labels = [t for ax in result.figure.axes for t in ax.texts if t.get_gid() == "leaf-label"]
    assert len(labels) == len(leaves)


def test_binary_tree_of_four_has_empty_branches_with_2m_equal_n():
    from beaconpursuit.views.figures import solution_tree, tree_params

    leaves = solution_tree(tree_params(None, 4))
    empty = [leaf for leaf in leaves if not leaf.gives_equilibrium]
    assert empty and all(2 * leaf.M == 4 for leaf in empty)


def test_pure_shape_trajectories_stay_on_the_manifold(built, runs):
    from beaconpursuit.theory.equilibria import find_equilibria
    from beaconpursuit.theory.pure_shape import asymptote, invariance_margin, manifold_distance

    nums = built["pure-shape-trajectories"].numbers
    traj = runs["spiral"]
    assert nums["k"] == 2
    assert nums["manifold_residual"] == float(np.max(manifold_distance(traj.shape_variables(), 2)))
    assert nums["manifold_residual"] < 1e-10
    assert nums["D_k"] == invariance_margin(traj.params, 2) < 0
    assert nums["circling_equilibria"] == len(find_equilibria(traj.params, branch="all")) == 0
    assert nums["radial_speed_asymptote"] == asymptote(traj.params, 2).radial_speed
    assert nums["radial_speed_simulated"] == pytest.approx(0.5, rel=0.05)
    assert nums["beacon_distance_end"] > 10 * nums["beacon_distance_start"]


def test_phase_portrait_shows_the_asymptote_and_the_spiral(built, runs):
    from beaconpursuit.theory.pure_shape import a6_angles, asymptote, delta_region

    result = built["phase-portrait"]
    nums = result.numbers
    params = runs["spiral"].params
    asym = asymptote(params, 2)
    assert nums["asymptote_kappa1"] == asym.kappa1
    assert nums["asymptote_over_pi"] == pytest.approx(5 / 6, abs=1e-12)  # the caption's 5 pi/6
    assert (nums["gamma_kn"], nums["alpha0_plus"], nums["alpha0_minus"]) == a6_angles(params, 2)
    delta = delta_region(params, 2)
    assert nums["delta_kappa1"] == (delta.kappa1_low, delta.kappa1_high)
    assert nums["delta_invariant"] is True
    assert nums["start"] == pytest.approx((5 * math.pi / 3, math.sqrt(3.0)))
    assert nums["reduced_outcome"] == "spiral-out"
    assert nums["kappa1_deviation"] < 1e-7 and nums["rho1_deviation"] < 1e-7
    ax = result.figure.axes[0]
    gids = {ln.get_gid() for ln in ax.lines}
    assert {"full-simulation", "spiral-start"} <= gids
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert any(np.allclose(ln.get_xdata(), asym.kappa1 % (2 * math.pi)) for ln in dashed)


def test_stability_map_numbers_come_from_the_theory(runs):
    from beaconpursuit.theory.pure_shape import invariance_margin
    from beaconpursuit.theory.stability import stability_map, stability_report

    result = F.build_figure("stability-map", trajectory=runs["circling"], resolution=41)
    nums = result.numbers
    spiral = shipped_scenario("spiral").params
    assert nums["fig4_D_k"] == invariance_margin(spiral, 2)
    assert nums["fig4_exists"] is False  # D_k < 0: outside the existence region
    fig2 = runs["circling"].params
    from beaconpursuit.views.figures.circling import circling_prediction

    eq = circling_prediction(runs["circling"]).equilibrium
    assert nums["fig2_run_margin"] == stability_report(fig2, eq).margin
    assert nums["fig2_run_verdict"] == "stable"
    grid = np.linspace(-math.pi, math.pi, 41)
    ds = stability_map(("alpha", grid), ("alpha0", grid), n=3, m=2, lam=0.5, mu=2.0)
    assert nums["fig4_grid"] == (41, 41)
    assert nums["fig4_exists_fraction"] == float(ds.exists.mean())
    assert nums["fig4_stable_fraction"] == float((ds.verdict == 1).mean())
    assert len(result.figure.axes) == 4  # two maps and their colour bars


def test_build_figure_rejects_bad_requests(runs):
    with pytest.raises(InvalidParameterError, match="must be one of the paper figures"):
        F.build_figure("fig:nope")
    with pytest.raises(InvalidParameterError, match="takes the options"):
        F.build_figure("binary-tree", resolution=3)
    with pytest.raises(InvalidParameterError, match="draws no simulation"):
        F.build_figure("binary-tree", trajectory=runs["circling"])
    with pytest.raises(InvalidParameterError, match="other parameters"):
        F.build_figure("circling", trajectory=runs["spiral"])
    with pytest.raises(InvalidParameterError, match="`n` must be"):
        F.build_figure("binary-tree", n=9)
    with pytest.raises(InvalidParameterError, match="need A1-A4"):
        F.build_figure("phase-portrait", scenario="circling", trajectory=runs["circling"])


def test_save_picks_the_format(built, tmp_path):
    result = built["binary-tree"]
    assert result.save(tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    assert result.save(tmp_path / "b", format="svg").name == "b.svg"
    assert result.save(tmp_path / "c.pdf").read_bytes()[:4] == b"%PDF"
    with pytest.raises(InvalidParameterError, match="`format` must be one of png, svg, pdf"):
        result.save(tmp_path / "d", format="jpg")


def test_build_all_shares_one_run_per_scenario(monkeypatch):
    from beaconpursuit.views.figures import registry as module

    calls = []
    real = module.run_scenario

    def counting(scenario):
        calls.append(scenario.name)
        return real(scenario)

    monkeypatch.setattr(module, "run_scenario", counting)
    out = module.build_all(("circling", "shape-variables", "binary-tree"))
    assert list(out) == ["circling", "shape-variables", "binary-tree"]
    assert calls == ["circling"]


def test_figures_need_no_display_and_no_pyplot(tmp_path):
    code = (
        "import os, sys\n"
        "os.environ.pop('DISPLAY', None); os.environ.pop('MPLBACKEND', None)\n"
        "from beaconpursuit.views.figures import build_figure\n"
        f"build_figure('binary-tree', n=3).save(r'{tmp_path / 'tree.png'}')\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert (tmp_path / "tree.png").stat().st_size > 0


# -- what a reader sees (after a draw, in the PNG's pixels) ------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_no_text_is_cut_off_and_no_title_sits_on_a_label(built, name):
    from drawn import colliding_labels, draw, outside

    fig = draw(built[name].figure)
    assert outside(fig) == []  # every title, label, tick label and note inside the figure
    assert colliding_labels(fig) == []


def test_circling_legend_leaves_the_paths_clear(built):
    from drawn import box, draw, overlap

    fig = draw(built["circling"].figure)
    paths = fig.axes[0]
    assert not overlap(box(paths.get_legend()), paths.bbox)
    title = fig.get_suptitle()
    assert "pi/6, pi/7, pi/8" in title  # the agents' order, not a set's (changes run to run)


def _vertices_in(line, bbox):
    xy = line.get_transform().transform(line.get_xydata())
    return int(bbox.count_contains(xy[np.isfinite(xy).all(axis=1)]))


def test_phase_portrait_streamlines_are_visible_and_the_legend_hides_no_curve(built):
    from matplotlib.colors import to_rgba

    from drawn import box, draw

    ax = built["phase-portrait"].figure.axes[0]
    (stream,) = [c for c in ax.collections if c.get_gid() == "streamlines"]
    assert len(stream.get_segments()) > 50
    assert min(stream.get_linewidths()) >= 0.6  # 0.6 pt lines shaded by speed were near white
    colors = np.atleast_2d(stream.get_colors())
    rgba = np.array([to_rgba(c) for c in colors])
    assert rgba[:, :3].max() <= 0.7  # at most a mid grey: visible on white and under Delta
    assert rgba[:, 3].min() >= 0.9
    fills = [c for c in ax.collections if c is not stream and c.get_zorder() < stream.get_zorder()]
    assert fills  # Delta's shading lies under the streamlines, not over them
    draw(ax.figure)
    legend = box(ax.get_legend())
    curves = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]  # nullclines, paths
    assert curves
    hidden = [(ln.get_label(), _vertices_in(ln, legend)) for ln in curves]
    assert [h for h in hidden if h[1]] == []  # upper right, it hid the kappa_1-nullcline
