"""Results show themselves: a readable __repr__ and a Jupyter _repr_html_ table with the key
numbers, for Trajectory, BatchResult, StabilityReport, EquilibriumSet, SweepRun, BasinResult."""

from __future__ import annotations

from html.parser import HTMLParser

import numpy as np
import pytest

from beaconpursuit._types import html_summary
from beaconpursuit.ensembles import SweepSpec, basins, run_sweep
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.events import radius_band
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.theory.equilibria import find_equilibria
from beaconpursuit.theory.stability import stability_report


class Table(HTMLParser):
    """The caption and the (header, cell) rows of one summary table; fails on bad nesting."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.open: list[str] = []
        self.caption = ""
        self.rows: dict[str, str] = {}
        self._key = ""
        self.feed(text)
        self.close()
        assert not self.open, f"unclosed tags {self.open}"

    def handle_starttag(self, tag, attrs):
        self.open.append(tag)
        if tag == "th":
            self._key = ""

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, (self.open, tag)
        self.open.pop()

    def handle_data(self, data):
        where = self.open[-1] if self.open else ""
        if where == "caption":
            self.caption += data
        elif where == "th":
            self._key += data
        elif where == "td":
            self.rows[self._key] = self.rows.get(self._key, "") + data


def table(obj) -> Table:
    return Table(obj._repr_html_())


def params() -> PursuitParams:
    return PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)


def test_trajectory_shows_its_numbers():
    p = params()
    tr = simulate(p, random_state(4, seed=1, radius=2.0), 2.0, dt=0.1, events=[radius_band(0, 9)])
    t = Table(tr._repr_html_())
    assert t.caption == "Trajectory"
    assert t.rows["n"] == "4" and t.rows["frames"] == str(tr.times.size) == "21"
    assert t.rows["t"] == "[0, 2]" and t.rows["status"] == "'success'"
    assert t.rows["method"] == "'rk4'" and t.rows["message"] == tr.message
    rho = tr.beacon_distances()[-1]
    assert t.rows["final_rho_b"] == f"{rho.min():.6g} to {rho.max():.6g}"
    assert t.rows["events"] == str([tr.t_events[0].size])
    assert repr(tr).startswith("Trajectory(n=4, frames=21, t=[0, 2], method='rk4'")


def test_a_collision_is_in_the_table():
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2,
                      beacon=(0.0, 10.0))  # fmt: skip
    tr = simulate(p, np.array([[-0.1025, 0.0, 0.0], [0.1025, 0.0, np.pi]]), 1.0)
    rows = table(tr).rows
    assert rows["status"] == "'collision'"
    assert rows["collision"] == f"agents 0 and 1 at t = {tr.collision.time:.6g}"


def test_batch_result_counts_its_statuses():
    res = simulate_batch(params(), np.stack([ring_state(4, 1.0), ring_state(4, 2.0)]), 1.0,
                         dt=0.1)  # fmt: skip
    t = table(res)
    assert t.caption == "BatchResult"
    assert t.rows["size"] == "2" and t.rows["status"] == "success: 2"
    assert t.rows["frames"] == "11" and t.rows["n"] == "4"
    assert "size=2" in repr(res) and "success: 2" in repr(res)


def test_stability_report_and_equilibrium_set_show_theirs():
    p = params()
    found = find_equilibria(p)
    r = stability_report(p, found.equilibria[0])
    t = table(r)
    assert t.caption == "StabilityReport"
    assert t.rows["spectral_abscissa"] == f"{r.spectral_abscissa:.6g}"
    assert t.rows["verdict"] == repr(r.verdict) and t.rows["message"] == r.message
    assert t.rows["equilibrium"] == found.equilibria[0].label
    assert f"spectral_abscissa={r.spectral_abscissa:.6g}" in repr(r)
    e = table(found)
    ccw = sum(eq.direction > 0 for eq in found)
    assert e.rows["equilibria"] == str(len(found)) and e.rows["ccw"] == str(ccw)
    for eq in found:
        assert e.rows[eq.label] == f"rho_b = {eq.rho_b:.9g}"
    assert repr(found).startswith(f"EquilibriumSet(equilibria={len(found)}")


def test_escaping_keeps_the_table_well_formed():
    t = Table(html_summary("a<b>", [("k<i>", "<td>&</td>")]))
    assert t.caption == "a<b>" and t.rows == {"k<i>": "<td>&</td>"}


@pytest.mark.slow
def test_sweep_results_show_theirs():
    base = params()
    spec = SweepSpec(base, axes=[("lam", [0.4, 0.5])], replicates=2, seed=3,
                     initial={"kind": "random", "radius": 2.0}, t_span=(0.0, 10.0), dt=0.05,
                     chunk_size=2)  # fmt: skip
    run = run_sweep(spec)
    t = table(run)
    assert t.caption == "SweepRun"
    assert t.rows["points"] == "2" and t.rows["replicates"] == "2"
    assert t.rows["chunks"] == str(run.chunks_total) and t.rows["store"] == "in memory"
    assert "dataset" not in repr(run) and repr(run).startswith("SweepRun(points=2")
    res = basins(base, 4, seed=5, t_end=10.0, initial={"kind": "random", "radius": 2.0})
    b = table(res)
    assert b.rows["runs"] == "4" and b.rows["seed"] == "5"
    for k, label in enumerate(res.labels):
        assert b.rows[label].startswith(f"{res.fractions[k]:.3f} ({res.counts[k]} runs")
