"""Stability plots: what is drawn, where the zero contour lies; nothing leaks into pyplot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from scipy.interpolate import RegularGridInterpolator

from beaconpursuit import InvalidParameterError, PursuitParams
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.theory.equilibria import find_equilibria
from beaconpursuit.theory.stability import (
    stability_along_path,
    stability_map,
    stability_report,
)
from beaconpursuit.views.plots import plot_spectrum, plot_stability_map, plot_stability_path
from beaconpursuit.views.plots.stability import PARAMETER_LABELS

CIRCLING = Path(__file__).resolve().parents[2] / "examples" / "circling.toml"
ALPHA = np.linspace(-np.pi, np.pi, 61)
ALPHA0 = np.linspace(-3.1, 3.1, 41)


@pytest.fixture(scope="module")
def square():
    """alpha x alpha0 for n = 10, m = 1: the margin changes sign inside the existence region."""
    return stability_map(("alpha", ALPHA), ("alpha0", ALPHA0), n=10, m=1, lam=0.5)


def contours(ax, label):
    return [c for c in ax.collections if isinstance(c, ContourSet) and c.get_label() == label]


def test_map_draws_the_zero_contour_where_the_margin_changes_sign(square):
    ax = plot_stability_map(square)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    (zero,) = contours(ax, "spectral abscissa = 0")
    assert list(zero.levels) == [0.0]
    vertices = np.concatenate([seg for seg in zero.allsegs[0] if len(seg)])
    assert len(vertices) > 10
    # Every vertex lies where the (linearly interpolated) margin is zero, inside the region
    # where the equilibrium exists.
    margin = RegularGridInterpolator((ALPHA0, ALPHA), square.spectral_abscissa.values)
    values = margin(vertices[:, ::-1])
    finite = values[np.isfinite(values)]
    assert finite.size > 0.9 * values.size
    scale = np.nanmax(np.abs(square.spectral_abscissa.values))
    assert np.max(np.abs(finite)) < 1e-9 * scale + 1e-12
    (boundary,) = contours(ax, "existence boundary")
    assert list(boundary.levels) == [0.5]
    assert ax.get_xlabel() == PARAMETER_LABELS["alpha"] and "alpha0" in ax.get_ylabel()
    assert len(ax.figure.axes) == 2  # the colour bar


def test_map_greys_out_where_no_equilibrium_exists(square):
    ax = plot_stability_map(square)
    mesh = ax.collections[0]
    data = mesh.get_array()
    np.testing.assert_array_equal(np.ma.getmaskarray(data).ravel(), ~square.exists.values.ravel())
    assert mesh.cmap.get_bad()[:3] == pytest.approx((0.82, 0.82, 0.82))
    assert mesh.norm.vmin < 0 < mesh.norm.vmax and mesh.norm(0.0) == pytest.approx(0.5)


def test_map_without_a_sign_change_has_no_zero_contour():
    ds = stability_map(
        ("alpha", np.linspace(-0.5, 0.5, 11)), ("alpha0", np.linspace(0.5, 1.0, 9)),
        n=10, m=1, lam=0.5,
    )  # fmt: skip
    assert bool((ds.verdict == 1).all())
    ax = plot_stability_map(ds)
    assert contours(ax, "spectral abscissa = 0") == [] and contours(ax, "existence boundary") == []


@pytest.mark.parametrize("variable", ["verdict", "frequency", "mode"])
def test_map_other_variables_keep_the_contours(square, variable):
    ax = plot_stability_map(square, variable=variable)
    assert len(contours(ax, "spectral abscissa = 0")) == 1


def test_map_of_the_theorem_only_and_bad_variables():
    ds = stability_map(("lam", np.linspace(0.05, 0.95, 30)), ("alpha", ALPHA), n=10, m=1,
                       alpha0=0.8, spectral_abscissa=False)  # fmt: skip
    with pytest.raises(InvalidParameterError, match="no 'spectral_abscissa'"):
        plot_stability_map(ds)
    ax = plot_stability_map(ds, variable="verdict")
    assert len(contours(ax, "spectral abscissa = 0")) == 1
    with pytest.raises(InvalidParameterError, match="`variable` must be one of"):
        plot_stability_map(ds, variable="exists")


def test_map_into_given_axes_and_nothing_in_pyplot(square):
    import matplotlib.pyplot as plt

    fig = Figure()
    ax = fig.add_subplot()
    assert plot_stability_map(square, ax) is ax
    assert plt.get_fignums() == []


def test_path_marks_each_change():
    p = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    path = stability_along_path(p, "alpha", np.linspace(-np.pi, np.pi, 300), m=3)
    assert len(path.changes) == 2 and not path.exists.all()
    ax = plot_stability_path(path)
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["spectral abscissa"].get_ydata(), path.spectral_abscissa)
    marks = lines["change of stability"]
    np.testing.assert_array_equal(marks.get_xdata(), [c.value for c in path.changes])
    np.testing.assert_array_equal(marks.get_ydata(), 0.0)
    assert [t.get_text() for t in ax.texts] == [f"k={c.mode} {c.kind}" for c in path.changes]
    assert {c.kind for c in path.changes} == {"real", "hopf"}
    shaded = [c for c in ax.collections if c.get_label() == "no equilibrium"]
    assert len(shaded) == 1
    assert ax.get_xlabel() == PARAMETER_LABELS["alpha"]


def test_spectrum_closed_form_and_numeric():
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    report = stability_report(p, m=1)
    ax = plot_spectrum(report)
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["shape space"].get_xdata(), report.spectrum.real)
    np.testing.assert_array_equal(
        lines["constraints"].get_ydata(), report.constraint_eigenvalues.imag
    )
    assert lines["shape space"].get_marker() != lines["constraints"].get_marker()
    assert "k=" in ax.texts[0].get_text()
    params = load_scenario(CIRCLING).params
    numeric = stability_report(params, find_equilibria(params).equilibria[1])
    ax = plot_spectrum(numeric, Figure().add_subplot())
    assert len(ax.get_lines()[2].get_xdata()) == 3 * params.n - 1
    assert ax.texts[0].get_text() == "leading"


def test_integer_axes_outline_cells_between_opposite_signs():
    from matplotlib.collections import LineCollection

    m, n = np.arange(1, 10), np.arange(2, 13)
    ds = stability_map(("m", m), ("n", n), lam=0.5, alpha=0.1, alpha0=0.3)
    ax = plot_stability_map(ds)
    (zero,) = [c for c in ax.collections if c.get_label() == "spectral abscissa = 0"]
    assert isinstance(zero, LineCollection) and not isinstance(zero, ContourSet)
    g = ds.spectral_abscissa.values
    # Every vertical edge at m + 1/2 separates two existing cells of opposite sign, and
    # every such pair of cells has its edge drawn.
    vertical = {
        (round(s[0, 0] - 0.5), round(s[:, 1].mean()))
        for s in zero.get_segments()
        if s[0, 0] == s[1, 0]
    }
    expected = {
        (int(m[j]), int(n[i]))
        for i in range(n.size)
        for j in range(m.size - 1)
        if np.isfinite(g[i, j]) and np.isfinite(g[i, j + 1]) and (g[i, j] > 0) != (g[i, j + 1] > 0)
    }
    assert vertical == expected and expected
    assert any(c.get_label() == "existence boundary" for c in ax.collections)


def test_axis_and_colour_bar_name_the_spectral_abscissa(square):
    ax = plot_stability_map(square)
    bar = ax.figure.axes[1]
    assert bar.get_ylabel().startswith("spectral abscissa") and "margin" not in bar.get_ylabel()
    params = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    path = stability_along_path(params, "alpha", np.linspace(-1.0, 1.0, 21), m=1)
    assert plot_stability_path(path).get_ylabel().startswith("spectral abscissa")


# -- what a reader sees: the eigenvalues' symbol is not the law's lambda ----------------------


def names_lambda(text):
    return any(s in text for s in (r"\lambda", "\u03bb", "lambda"))


@pytest.mark.parametrize(
    ("axes", "fixed"),
    [
        ((("alpha", ALPHA), ("alpha0", ALPHA0)), {"lam": 0.5}),  # the title holds lambda
        ((("lam", np.linspace(0.1, 0.9, 17)), ("alpha0", ALPHA0)), {"alpha": 0.5}),  # x axis
    ],
    ids=["title", "axis"],
)
def test_map_colour_bar_label_sits_clear_of_the_title_and_its_lambda(axes, fixed):
    from drawn import box, draw, overlap

    ax = plot_stability_map(stability_map(*axes, n=10, m=1, **fixed))
    label = ax.figure.axes[1].yaxis.label  # the colour bar's
    draw(ax.figure)
    assert label.get_text() and not overlap(box(label), box(ax.title))
    beside = [ax.title.get_text(), ax.get_xlabel(), ax.get_ylabel()]
    assert any(names_lambda(t) for t in beside)  # lambda names the law's parameter here ...
    assert not names_lambda(label.get_text())  # ... so the eigenvalues do not take its symbol


def test_path_and_spectrum_axes_keep_lambda_for_the_parameter():
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    ax = plot_stability_path(stability_along_path(p, "lam", np.linspace(0.1, 0.9, 17), m=1))
    assert names_lambda(ax.get_xlabel()) and not names_lambda(ax.get_ylabel())
    ax = plot_spectrum(stability_report(p, m=1))
    assert not names_lambda(ax.get_xlabel() + ax.get_ylabel())
    assert "eigenvalue" in ax.get_xlabel() and "eigenvalue" in ax.get_ylabel()


def test_path_labels_stay_inside_the_axes_when_the_margin_barely_rises_over_zero():
    from beaconpursuit.theory.design import design_orbit
    from drawn import box, draw, overlap

    p = design_orbit(8, 1.5).params  # along lam its margin rises to only ~0.006 above zero
    path = stability_along_path(p, "lam", np.linspace(0.05, 0.95, 120), m=1)
    assert path.changes and np.nanmax(path.margin) < 0.1 * -np.nanmin(path.margin)
    ax = plot_stability_path(path)
    draw(ax.figure)
    for text in ax.texts:
        b = box(text)
        assert ax.bbox.y0 <= b.y0 and b.y1 <= ax.bbox.y1, text.get_text()
        assert not overlap(b, box(ax.title))


def test_map_legend_names_the_spectral_abscissa_and_margin_is_an_alias(square):
    """The dashed line's legend entry reads "spectral abscissa = 0"; ``variable="margin"`` and a
    Dataset that still calls its variable ``margin`` draw the same figure data."""
    ax = plot_stability_map(square)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "spectral abscissa = 0" in texts and not any("margin" in t for t in texts)

    def drawn(ax):
        (mesh,) = [c for c in ax.collections if c.get_array() is not None
                   and c.get_array().ndim == 2]  # fmt: skip
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        return np.ma.filled(mesh.get_array(), np.nan), legend, mesh.colorbar.ax.get_ylabel()

    want = drawn(ax)
    old = square.rename({"spectral_abscissa": "margin"})
    for other in (plot_stability_map(square, variable="margin"), plot_stability_map(old)):
        got = drawn(other)
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1:] == want[1:]
