"""Basin bars as a reader sees them: each percentage readable above its whisker."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from beaconpursuit.views.plots import plot_basins
from drawn import box, draw, overlap


def basin_result(fractions, half_widths):
    """A BasinResult-like record: fractions with intervals of the given half-widths."""
    f = np.asarray(fractions, dtype=float)
    w = np.asarray(half_widths, dtype=float)
    return SimpleNamespace(
        labels=[f"basin {i}" for i in range(f.size)] + ["collision"],
        fractions=np.append(f, 0.0),  # a basin nobody reached: no bar
        ci_low=np.append(np.clip(f - w, 0.0, 1.0), 0.0),
        ci_high=np.append(np.clip(f + w, 0.0, 1.0), 0.0),
        counts=np.append(np.round(100 * f), 0),
        confidence=0.95,
    )


@pytest.mark.parametrize(
    ("fractions", "half_widths"),
    [
        ([0.16, 0.45, 0.21, 0.14, 0.04], [0.07, 0.1, 0.08, 0.07, 0.04]),  # a 100-run basins plot
        ([0.97, 0.03], [0.03, 0.03]),  # a whisker that reaches 1
    ],
    ids=["typical", "near-one"],
)
def test_each_percentage_sits_above_its_whisker_cap(fractions, half_widths):
    ax = plot_basins(basin_result(fractions, half_widths))
    draw(ax.figure)
    labels = [t for t in ax.texts if t.get_text().endswith("%")]
    assert [t.get_text() for t in labels] == [f"{f:.1%}" for f in fractions]
    whisker = ax.containers[-1]  # the ErrorbarContainer: (data line, caps, bar lines)
    caps = whisker.lines[1]
    assert len(caps) == 2  # lower and upper caps, one marker per bar each
    upper = max(caps, key=lambda c: float(np.sum(c.get_ydata())))
    centres = ax.transData.transform(upper.get_xydata())  # each cap's centre, in pixels
    cap_half_height = 0.5 * upper.get_markersize() * ax.figure.dpi / 72.0
    bars = list(ax.patches)
    for label, (x, y), bar in zip(labels, centres, bars, strict=True):
        b = box(label)
        assert b.y0 >= y + cap_half_height, (label.get_text(), b.y0, y)  # above the cap
        assert b.x0 < x < b.x1  # and centred over it
        assert not overlap(b, box(bar)) or b.y0 >= box(bar).y1  # never inside the bar
    top = ax.bbox.y1
    assert all(box(t).y1 <= top for t in labels)  # inside the axes, under the title
    assert not any(overlap(box(t), box(ax.title)) for t in labels)



def test_sigma_runs_read_as_counts_not_numbers():
    labels = ["ccw sigma=(+,+,+,+,+,+,+,+,+,+) m=2", "cw sigma=(+,+,+,+,+,+,+,+,-,-) m=1"]
    result = SimpleNamespace(labels=labels, fractions=np.array([0.6, 0.4]),
                             ci_low=np.array([0.5, 0.3]), ci_high=np.array([0.7, 0.5]),
                             counts=np.array([6, 4]), confidence=0.95)  # fmt: skip
    ax = plot_basins(result)
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks == ["ccw m=2\nsigma=+\u00d710", "cw m=1\nsigma=+\u00d78,-\u00d72"]
    for tick, label in zip(ticks, labels, strict=True):  # the runs give back every sign
        runs = [r.split("\u00d7") for r in tick.split("sigma=")[1].split(",")]
        signs = ",".join(",".join([s] * int(k)) for s, k in runs)
        assert f"sigma=({signs})" in label
