r"""Theory beside simulation: the paper reproduced, as a Markdown and a self-contained HTML report.

:func:`reproduce` rebuilds every registered paper figure (:mod:`beaconpursuit.views.figures`)
and sets, for each claim of the paper, the theory's number beside the simulation's:

* Theorem `prop:existenceProp`: the predicted radius against the Figure 2 run, and against runs
  of the same law from other seeds;
* Theorem `THM:MAIN_Stability`: each verdict against a simulation from a perturbed equilibrium;
* Theorems `prop:invariantManifold` and `prop:invariantRegionReducedDynamics`: the M_k residual
  along the Figure 4 run and its distance from the reduced flow;
* Sec. `sec:reducedDynamics`: the asymptote against the simulated kappa_1;
* beyond the paper: the periodic orbits with precession that random starts of Figure 2's
  parameters approach (:func:`figure2_orbits`), with their Floquet verdicts;
* the errata found, read from ``docs/errata.md`` of the source tree when there is one.

:func:`scenario_report` does the same for one scenario file. Both write ``*.md`` (figures linked
as PNG files beside it) and ``*.html`` (one file, figures embedded as base64, no network), and
return the paths written.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..atomic import write_text
from ..errors import InvalidParameterError, show_value
from .figures import FIGURES, FigureResult, build_figure
from .figures.claims import (
    Claim,
    asymptote_claim,
    claim_table,
    manifold_claim,
    number_rows,
    stability_claim,
    theorem1_claim,
)
from .figures.document import DocFigure, Document, render_html, render_markdown
from .figures.scenarios import (
    display_source,
    resolve_scenario,
    run_scenario,
    shipped_scenario,
    source_root,
)
from .paper_labels import in_words

if TYPE_CHECKING:  # pragma: no cover
    from ..files.scenario import Scenario
    from ..simulation.trajectory import Trajectory

__all__ = [
    "ORBIT_STARTS",
    "REPORT_FILES",
    "Claim",
    "errata_sections",
    "figure2_orbits",
    "paper_claims",
    "read_errata",
    "reproduce",
    "scenario_report",
]

#: The files :func:`reproduce` writes besides ``figures/<name>.png``.
REPORT_FILES = ("report.md", "report.html", "numbers.json")

#: Random starts of Figure 2's parameters whose periodic runs give the report's orbits (the
#: starts of ``beaconpursuit basins circling --replicates 20 --orbits``).
ORBIT_STARTS = 20

Progress = Callable[[str], None]

_ERRATA_ITEM = re.compile(r"^\d+\.\s+\*\*(.+?)\*\*")


def _tell(progress: Progress | None, message: str) -> None:
    if progress is not None:
        progress(message)


# -- errata -------------------------------------------------------------------------------------


def read_errata(path: str | PathLike[str] | None = None) -> tuple[str | None, str]:
    """The text of the errata and where it came from.

    Parameters
    ----------
    path : path-like, optional
        Default: ``docs/errata.md`` of the source tree, else of the working directory, read at
        run time.

    Returns
    -------
    (str or None, str)
        The Markdown text (None when there is no such file, e.g. in an installed wheel) and its
        path or a note saying why it is missing.
    """
    if path is None:
        # The source tree of an editable install, else the working directory (a checkout
        # with the package installed from a wheel): the errata are not installed with it.
        root = source_root()
        candidates = [root / "docs" / "errata.md"] if root is not None else []
        candidates.append(Path.cwd() / "docs" / "errata.md")
        path = next((c for c in candidates if c.is_file()), None)
        if path is None:
            return None, (
                "docs/errata.md is not installed with the package; see the source repository"
            )
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8"), str(p)
    except OSError as err:
        return None, f"{p} could not be read ({err.strerror or err})"


def errata_sections(text: str) -> list[tuple[str, list[str]]]:
    """The errata's sections (``## ...``) with their items (``### ...`` or ``1. **...**``).

    Examples
    --------
    >>> errata_sections("# E\\n## A\\n### one\\ntext\\n## B\\n1. **two.** more\\n")
    [('A', ['one']), ('B', ['two.'])]
    """
    sections: list[tuple[str, list[str]]] = []
    for line in text.splitlines():
        if line.startswith("## "):
            sections.append((line[3:].strip(), []))
        elif sections and line.startswith("### "):
            sections[-1][1].append(line[4:].strip())
        elif sections and (match := _ERRATA_ITEM.match(line)):
            sections[-1][1].append(match.group(1).strip())
    return sections


def _errata_block(doc: Document, path: str | PathLike[str] | None) -> None:
    text, where = read_errata(path)
    doc.heading("Errata found")
    if text is None:
        doc.paragraph(f"No errata file was found: {where}.")
        return
    doc.paragraph(
        f"Where the paper is ambiguous or wrong, what the code does instead (from `{where}`, "
        "read when this report was made; the numbers that show each one are in that file)."
    )
    for section, items in errata_sections(text):
        # the errata cite the paper by its labels; the report by its numbers
        doc.heading(in_words(section), level=3)
        doc.bullets([in_words(item) for item in items] or ["(no items)"])


# -- the reproduction ---------------------------------------------------------------------------


def paper_claims(
    runs: dict[str, Trajectory], scenarios: dict[str, Scenario] | None = None
) -> tuple[Claim, ...]:
    """Every claim of the paper, theory beside simulation (see the module docstring).

    Parameters
    ----------
    runs : dict
        ``{"circling": run of the Figure 2 scenario, "spiral": run of the Figure 4 scenario}``.
    scenarios : dict, optional
        The scenarios of those runs; default the shipped ones.
    """
    scen = dict(scenarios or {})
    for name in ("circling", "spiral"):
        if name not in runs:
            raise InvalidParameterError(
                f"`runs` must hold a {show_value(name)} run, got {sorted(runs)}"
            )
        scen.setdefault(name, shipped_scenario(name))
    return (
        theorem1_claim(runs["circling"], scen["circling"]),
        stability_claim(runs["circling"].params),
        manifold_claim(runs["spiral"]),
        asymptote_claim(scen["spiral"]),
    )


def figure2_orbits(
    scenario: Scenario | None = None, starts: int = ORBIT_STARTS
) -> tuple[list[dict[str, object]], int]:
    """The periodic orbits that random starts of Figure 2's parameters approach.

    The starts and runs of :func:`~beaconpursuit.ensembles.basins` (the scenario's recipe,
    span and integrator), the periodic runs named by their orbit (``orbits=True``).

    Parameters
    ----------
    scenario : Scenario, optional
        Default: the shipped ``circling`` scenario (Figure 2).
    starts : int
        Random starts, >= 1.

    Returns
    -------
    (list of dict, int)
        Per orbit, P1 first (``NamedOrbit.to_dict()``: name, label, period, precession,
        index_shift, stable, largest, residual, runs, state0); and the number of starts.
    """
    from ..ensembles import basins

    scen = scenario if scenario is not None else shipped_scenario("circling")
    result = basins(scen, starts, orbits=True)
    return [o.to_dict() for o in result.orbits], int(result.replicates)


def _orbits_block(doc: Document, orbits: list[dict[str, object]], starts: int) -> None:
    doc.heading("Periodic orbits")
    doc.paragraph(
        "Beyond the paper (its Sec. 7 sees periodic trajectories with precession that leave "
        f"every M_k): of {starts} random starts of the Figure 2 parameters (the scenario's "
        "recipe and seed), the runs that neither settle nor collide but repeat approach these "
        "relative periodic orbits, refined by Newton shooting: after one period the shape "
        "returns with the formation turned about the beacon by the precession. The largest "
        "modulus of the non-trivial Floquet multipliers decides the stability."
    )
    if not orbits:
        doc.paragraph("No run of these starts approached a periodic orbit.")
        return
    rows = [
        [
            str(o["name"]),
            f"{o['period']:.6g}",
            f"{o['precession']:.6g}",
            str(o["index_shift"]),
            f"{o['largest']:.4g}",
            "stable" if o["stable"] else "unstable",
            f"{o['residual']:.2g}",
            f"{o['runs']} of {starts}",
        ]
        for o in orbits
    ]
    doc.table(
        ["orbit", "period", "precession (rad)", "index shift", "largest multiplier",
         "verdict", "shooting residual", "runs"],
        rows,
    )  # fmt: skip


def _png(result: FigureResult, path: Path) -> DocFigure:
    written = result.save(path)
    caption = f"{result.title}. {result.caption}"
    shown = in_words(result.label)
    if result.label and not result.title.startswith(shown):
        caption = f"{shown}: " + caption
    return DocFigure(f"figures/{written.name}", written.read_bytes(), result.name, caption)


def _claims_block(doc: Document, claims: tuple[Claim, ...]) -> None:
    doc.heading("The claims, theory beside simulation")
    doc.table(["claim", "paper", "theory", "simulation", "verdict"], claim_table(claims))
    for claim in claims:
        doc.heading(claim.title)
        doc.paragraph(f"**Paper** (`{claim.paper}`): {claim.statement}")
        doc.paragraph(f"**Theory**: {claim.theory}")
        doc.paragraph(f"**Simulation**: {claim.simulation}")
        doc.paragraph(f"**Verdict**: {'agrees' if claim.agrees else 'disagrees'}.")
        doc.table(list(claim.header), [list(r) for r in claim.rows])
        doc.paragraph(claim.note)


def reproduce(
    out_dir: str | PathLike[str],
    *,
    progress: Progress | None = None,
    errata: str | PathLike[str] | None = None,
) -> list[Path]:
    """Rebuild every paper figure and write the theory-beside-simulation report.

    Parameters
    ----------
    out_dir : path-like
        Created if missing. Receives ``figures/<name>.png`` for every figure of
        :data:`~beaconpursuit.views.figures.FIGURES`, ``report.md`` (linking them),
        ``report.html`` (self-contained: figures embedded) and ``numbers.json`` (every number
        of every figure and every claim).
    progress : callable, optional
        Called with a short message as each step starts.
    errata : path-like, optional
        The errata file; default ``docs/errata.md`` of the source tree (a note when absent).

    Returns
    -------
    list of pathlib.Path
        Every file written: the figures in registry order, then :data:`REPORT_FILES`.
    """
    from .. import __version__

    out = Path(out_dir)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    scenarios = {name: shipped_scenario(name) for name in ("circling", "spiral")}
    runs: dict[str, Trajectory] = {}
    for name, scen in scenarios.items():
        _tell(progress, f"simulating {display_source(scen)}")
        runs[name] = run_scenario(scen)
    written: list[Path] = []
    figures: dict[str, FigureResult] = {}
    pictures: dict[str, DocFigure] = {}
    for name, spec in FIGURES.items():
        _tell(progress, f"figure {name}")
        result = build_figure(name, trajectory=runs[spec.scenario] if spec.uses_run else None)
        figures[name] = result
        pictures[name] = _png(result, figdir / f"{name}.png")
        written.append(figdir / f"{name}.png")
    _tell(progress, "claims: theory beside simulation")
    claims = paper_claims(runs, scenarios)
    _tell(progress, "periodic orbits")
    orbits, starts = figure2_orbits(scenarios["circling"])

    doc = Document("Collective Motion under Beacon-referenced Cyclic Pursuit: reproduced")
    agreed = sum(c.agrees for c in claims)
    doc.paragraph(
        f"Galloway and Dey's figures rebuilt by beaconpursuit {__version__} from the shipped "
        f"scenarios ({', '.join(display_source(s) for s in scenarios.values())}), and each claim "
        f"of the paper set beside a simulation: {agreed} of {len(claims)} claims agree."
    )
    _claims_block(doc, claims)
    _orbits_block(doc, orbits, starts)
    doc.heading("Figures")
    for name, result in figures.items():
        doc.heading(f"{name}" + (f" ({in_words(result.label)})" if result.label else ""), level=3)
        doc.figure(pictures[name])
        doc.paragraph(f"Rebuilt from `{result.scenario}`. The numbers it shows:")
        doc.table(["number", "value", "meaning"], number_rows(result.numbers, result.meanings))
    _errata_block(doc, errata)

    paths = {name: out / name for name in REPORT_FILES}
    write_text(paths["report.md"], render_markdown(doc))
    write_text(paths["report.html"], render_html(doc))
    numbers = {
        "version": __version__,
        "figures": {name: r.to_dict() for name, r in figures.items()},
        "claims": [c.to_dict() for c in claims],
        "periodic_orbits": {"starts": starts, "orbits": orbits},
    }
    write_text(paths["numbers.json"], json.dumps(numbers, indent=1) + "\n")
    return [*written, *paths.values()]


# -- one scenario -------------------------------------------------------------------------------


def _fmt(value: float, digits: int = 10) -> str:
    return f"{value:.{digits}g}" if np.isfinite(value) else "n/a"


def _theorem1_block(doc: Document, traj: Trajectory) -> None:
    from ..theory.equilibria import find_equilibria
    from ..theory.stability import stability_report
    from .figures.circling import SETTLE_TOL, circling_prediction

    params = traj.params
    doc.heading("Theorem 1: circling equilibria")
    if not params.satisfies_a1_a3():
        doc.paragraph("A1-A3 do not hold (speeds, gains or alpha_0 differ): Theorem 1 does not "
                      "apply.")  # fmt: skip
        return
    listed = find_equilibria(params)
    pred = circling_prediction(traj)
    eq = pred.equilibrium
    final = traj.beacon_distances()[-1]
    if eq is None:
        doc.paragraph(f"The final state is near no circling equilibrium: {pred.match.reason}")
    else:
        verdict = stability_report(params, eq)
        state = "reached" if pred.reached else "nearest (not reached)"
        doc.table(
            ["", "theory", "simulation"],
            [
                ["equilibrium", f"{eq.label} ({state})",
                 f"shape distance {pred.match.distance:.2e}"],
                ["radius rho_b", _fmt(eq.rho_b),
                 f"mean rho_ib(t_end) = {_fmt(float(final.mean()))}"],
                ["max abs(rho_ib - rho_b)", "0", f"{pred.radius_error[-1]:.2e}"],
                ["settled (below " + f"{SETTLE_TOL:g})", "",
                 f"from t = {_fmt(pred.settle_time, 5)}"],
                ["angular speed", _fmt(eq.angular_speed), _fmt(pred.simulated_angular_speed)],
                ["Theorem 2",
                 f"{verdict.verdict}, spectral abscissa {verdict.spectral_abscissa:.4g}",
                 "reached" if pred.reached else "not reached"],
            ],
        )  # fmt: skip
    if len(listed):
        rows = []
        for e in listed.equilibria[:24]:
            r = stability_report(params, e)
            rows.append([e.label, _fmt(e.rho_b, 8), r.verdict, f"{r.spectral_abscissa:.4g}"])
        doc.paragraph(f"The {len(listed)} equilibria of the leftmost branch, with Theorem 2:")
        doc.table(["equilibrium", "rho_b", "verdict", "spectral abscissa"], rows)
    else:
        doc.paragraph(f"No circling equilibrium on the leftmost branch: {listed.reason}")


def _manifold_block(doc: Document, traj: Trajectory) -> None:
    from ..theory.pure_shape import manifold_membership, predict_manifold_motion
    from .figures.pure_shape import ON_MANIFOLD_ATOL, manifold_run

    params = traj.params
    doc.heading("Pure-shape manifolds M_k")
    if not params.is_homogeneous():
        doc.paragraph("A1-A4 do not hold: the manifolds M_k of Theorem 3 are not defined here.")
        return
    member = manifold_membership(traj.shape_variables()[0], atol=ON_MANIFOLD_ATOL)
    if not member.on_manifold:
        doc.paragraph(
            f"The run does not start on a manifold M_k (nearest M_{member.k} at distance "
            f"{member.distance:.3g}); Theorems 3-4 say nothing about it."
        )
        return
    run = manifold_run(traj)
    pred = predict_manifold_motion(params, traj.states[0], t_max=traj.t_final)
    doc.table(
        ["", "theory", "simulation"],
        [
            ["manifold", f"M_{run.k}", f"max residual {float(np.max(run.distance)):.2e}"],
            ["D_k (equation (83))", f"{run.delta.margin:.6g}", ""],
            ["outcome", pred.outcome, f"rho_1 {_fmt(float(run.rho1[0]), 6)} -> "
             f"{_fmt(float(run.rho1[-1]), 6)}"],
            ["kappa_1(t_end)", _fmt(float(np.mod(run.reduced_kappa1[-1] + np.pi, 2 * np.pi)
                                          - np.pi)) + " (reduced flow)",
             _fmt(float(np.mod(run.kappa1[-1] + np.pi, 2 * np.pi) - np.pi))],
            ["asymptote kappa_inf", _fmt(run.asymptote.kappa1), ""],
            ["d rho_ib / dt (late)", _fmt(run.asymptote.radial_speed, 6),
             _fmt(run.radial_speed, 6)],
        ],
    )  # fmt: skip


def scenario_report(
    scenario: Scenario | str | PathLike[str],
    out_dir: str | PathLike[str],
    *,
    progress: Progress | None = None,
) -> list[Path]:
    """Run one scenario and write its theory-beside-simulation report.

    Parameters
    ----------
    scenario : Scenario, path or shipped scenario name
    out_dir : path-like
        Receives ``<name>.png`` (the run: paths and shape variables), ``<name>-report.md`` and
        ``<name>-report.html`` (self-contained).
    progress : callable, optional
        Called with a short message as each step starts.

    Returns
    -------
    list of pathlib.Path
        The figure, the Markdown page and the HTML page.
    """
    from .plots import plot_run, save_figure

    scen = resolve_scenario(scenario, "circling")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _tell(progress, f"simulating {display_source(scen)}")
    traj = run_scenario(scen)
    png = save_figure(plot_run(traj), out / f"{scen.name}.png")
    doc = Document(f"Scenario {scen.name}: theory beside simulation")
    doc.paragraph(scen.description or f"The scenario {scen.name}.")
    p = traj.params
    doc.table(
        ["", ""],
        [
            ["source", display_source(scen)],
            ["n, lambda", f"{p.n}, {p.lam:g}"],
            ["run", f"{traj.status}: {traj.message}"],
            ["integrator", f"{traj.method}, dt = {traj.settings.get('dt')}"],
            ["initial", f"{scen.initial.kind}, seed {scen.seed}"],
        ],
    )
    doc.figure(
        DocFigure(png.name, png.read_bytes(), scen.name, "The run: paths and shape variables")
    )
    fails = scen.setup.closed_forms_apply(scen.params)
    if fails is None:
        _tell(progress, "Theorem 1 and 2")
        _theorem1_block(doc, traj)
        _tell(progress, "pure-shape manifolds")
        _manifold_block(doc, traj)
    else:  # another law, graph, beacons or lambda: the paper's theorems say nothing here
        doc.heading("The paper's closed forms")
        doc.paragraph(f"They do not apply to this scenario: {fails}.")
    md = out / f"{scen.name}-report.md"
    page = out / f"{scen.name}-report.html"
    write_text(md, render_markdown(doc))
    write_text(page, render_html(doc))
    return [png, md, page]
