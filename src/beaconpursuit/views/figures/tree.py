r"""Figure `fig:tree_1` rebuilt: the binary solution tree of Theorem 1 for a small n.

Private: registered in :mod:`beaconpursuit.views.figures` as ``binary-tree``.

`angle_condition_n` leaves two choices per agent, kappa_{i+1} - alpha_{i+1} = kappa_i - alpha_i
or pi - (kappa_i - alpha_i) (`Solution_normal`, `Solution_abnormal`), so with alpha* = kappa_1 -
alpha_1 at the root every branch of the tree is a sign pattern sigma with sigma_1 = +1: 2^(n-1)
leaves, the leftmost one sigma = (1, ..., 1) (`remark:leftbranch`). A leaf gives an equilibrium
for each m where the conditions of Theorem `prop:existenceProp` hold
(:func:`~beaconpursuit.theory.equilibria.evaluate_candidate`); leaves with 2M = n give none (a
continuum when sum alpha_i is a multiple of pi). Since (sigma, m) and (-sigma, m) are one
equilibrium (``docs/errata.md``), fixing sigma_1 = +1 at the root loses none.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...errors import InvalidParameterError, show_value
from ...params import PursuitParams
from .result import FigureResult, NumberTable
from .scenarios import display_source, resolve_scenario

__all__ = ["MAX_TREE_N", "TreeLeaf", "binary_tree_figure", "solution_tree", "tree_params"]

#: Largest n drawn (2^(n-1) leaves).
MAX_TREE_N = 6
_DEFAULT_TREE_N = 4


@dataclasses.dataclass(frozen=True)
class TreeLeaf:
    """One branch of the solution tree.

    Attributes
    ----------
    sigma : tuple of int
        The branch (sigma_1 = +1).
    M : int
        Number of +1 in sigma.
    equilibria : tuple of (int, int, str, float)
        (direction, m, label, rho_b) of every equilibrium on this branch, m in [0, 2|2M - n|);
        the label is the canonical name under which :func:`find_equilibria` lists it.
    family : bool
        2M = n and a continuum of equilibria exists on this branch.
    note : str
        Why the branch gives none, or the canonical names of its equilibria where they differ
        from (sigma, m): (sigma, m) and (-sigma, m) are one equilibrium, and when cos alpha* = 0
        every branch meets the leftmost one.
    """

    sigma: tuple[int, ...]
    M: int
    equilibria: tuple[tuple[int, int, str, float], ...]
    family: bool
    note: str

    @property
    def gives_equilibrium(self) -> bool:
        return bool(self.equilibria) or self.family

    def summary(self) -> str:
        """``ccw m=1,2,3; cw m=5,6,7``, or the note when there is none."""
        if not self.equilibria:
            return self.note
        parts = []
        for direction, name in ((1, "ccw"), (-1, "cw")):
            ms = [str(m) for d, m, _, _ in self.equilibria if d == direction]
            if ms:
                parts.append(f"{name} m={','.join(ms)}")
        return "; ".join(parts)


def _sigma_text(sigma: tuple[int, ...]) -> str:
    return "(" + ",".join("+" if s > 0 else "-" for s in sigma) + ")"


def tree_params(scenario: Any = None, n: int = _DEFAULT_TREE_N) -> PursuitParams:
    """The law of a scenario (default: Figure 2) for its first ``n`` agents.

    lambda, mu and alpha_0 are the scenario's; alpha_i are those of its agents 1..n.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 2 <= n <= MAX_TREE_N:
        raise InvalidParameterError(
            f"`n` must be an integer in 2..{MAX_TREE_N}, got {show_value(n)}"
        )
    scen = resolve_scenario(scenario, "circling")
    p = scen.params
    if not p.satisfies_a1_a3():
        raise InvalidParameterError("Theorem 1 needs A1-A3; the scenario's parameters break them")
    if p.n < n:
        raise InvalidParameterError(f"`n` = {n} exceeds the scenario's {p.n} agents")
    return PursuitParams.from_common(
        int(n), lam=p.lam, mu=p.mu_common, alpha0=p.alpha0, alpha=p.alpha[:n],
        speed=p.speed_common, beacon=p.beacon,
    )  # fmt: skip


def solution_tree(params: PursuitParams) -> tuple[TreeLeaf, ...]:
    """Every branch of the tree of Theorem 1, leftmost first, with the equilibria it gives.

    Raises
    ------
    InvalidParameterError
        For n > :data:`MAX_TREE_N`, or parameters breaking A1-A3.
    """
    from ...theory.equilibria import Equilibrium, equilibrium_families, evaluate_candidate, m_period

    n = params.n
    if n > MAX_TREE_N:
        raise InvalidParameterError(f"the tree is drawn for n <= {MAX_TREE_N}, got n = {n}")
    families = {f.sigma for f in equilibrium_families(params)}
    leaves = []
    for rest in itertools.product((1, -1), repeat=n - 1):
        sigma = (1, *rest)
        M = sigma.count(1)
        if n == 2 * M:
            fam = sigma in families
            note = "continuum (2M = n)" if fam else "none: 2M = n, sum alpha_i not k pi"
            leaves.append(TreeLeaf(sigma, M, (), fam, note))
            continue
        found = []
        renamed = []
        for m in range(m_period(n, M)):
            got = evaluate_candidate(params, sigma, m)
            if isinstance(got, Equilibrium):
                found.append((got.direction, m, got.label, float(got.rho_b)))
                if got.sigma != sigma:
                    renamed.append(got.label)
        if not found:
            note = "none: the conditions (24) / (31) of Theorem 1 fail for every m"
        elif renamed and n > 2 * M:
            note = f"same as sigma={_sigma_text(tuple(-s for s in sigma))}"
        elif renamed:
            note = "listed as " + ", ".join(renamed)
        else:
            note = ""
        leaves.append(TreeLeaf(sigma, M, tuple(found), False, note))
    return tuple(leaves)


def binary_tree_figure(*, scenario: Any = None, n: int = _DEFAULT_TREE_N) -> FigureResult:
    """Figure `fig:tree_1`: the solution tree of `angle_condition_n`, branches marked.

    Nodes are alpha* (`Solution_normal`, sigma_i = +1) or alpha_c* = pi - alpha*
    (`Solution_abnormal`, sigma_i = -1), one column per agent; a leaf that gives an equilibrium
    is filled and labelled with its sigma and the m of each equilibrium (direction ccw/cw).

    Parameters
    ----------
    scenario : Scenario, path or shipped name, optional
        Where lambda, mu, alpha_0 and alpha_1..alpha_n come from; default Figure 2's
        (``examples/circling.toml``).
    n : int
        Number of agents, 2..6 (default 4).

    Returns
    -------
    FigureResult
        ``numbers["leaf <sigma>"]`` is each leaf's label; ``numbers["equilibria"]`` the number of
        distinct equilibria on the tree, equal to ``len(find_equilibria(params, branch="all"))``.
    """
    from ...theory.equilibria import find_equilibria

    scen = resolve_scenario(scenario, "circling")
    params = tree_params(scen, n)
    leaves = solution_tree(params)
    nums = NumberTable()
    nums.add("n", params.n, "number of agents (the first n of the scenario)")
    nums.add("lam", params.lam, "lambda")
    nums.add("mu", params.mu_common, "mu")
    nums.add("alpha0", params.alpha0, "alpha_0 (rad)")
    nums.add("alpha", tuple(float(a) for a in params.alpha), "alpha_1..alpha_n (rad)")
    nums.add("leaves", len(leaves), "branches of the tree, 2^(n-1)")
    nums.add("leaves_with_equilibria", sum(leaf.gives_equilibrium for leaf in leaves),
             "branches that give at least one equilibrium")  # fmt: skip
    distinct = {label for leaf in leaves for _, _, label, _ in leaf.equilibria}
    nums.add("equilibria", len(distinct), "distinct circling equilibria on the tree")
    everything = find_equilibria(params, branch="all")
    nums.add("find_equilibria", len(everything), 'len(find_equilibria(params, branch="all"))')
    for leaf in leaves:
        nums.add(f"leaf {_sigma_text(leaf.sigma)}", leaf.summary(),
                 f"M = {leaf.M}: the equilibria of this branch")  # fmt: skip

    L = len(leaves)
    # Columns 1.4 inches apart, 6 inches for the leaf labels.
    fig = Figure(figsize=(1.4 * (n - 1) + 6.8, max(3.5, 0.55 * L + 1.5)), layout="constrained")
    ax = fig.add_subplot()
    # Leaf j sits at height L - 1 - j; a node at depth d spans 2^(n-1-d) leaves.
    ys: dict[tuple[int, ...], float] = {}
    for j, leaf in enumerate(leaves):
        ys[leaf.sigma] = float(L - 1 - j)
    for depth in range(n - 1, 0, -1):
        for prefix in itertools.product((1, -1), repeat=depth - 1):
            node = (1, *prefix)
            ys[node] = 0.5 * (ys[(*node, 1)] + ys[(*node, -1)])
    good = {leaf.sigma for leaf in leaves if leaf.gives_equilibrium}
    for node, y in ys.items():
        d = len(node) - 1
        if d + 1 < n:
            for s in (1, -1):
                child = (*node, s)
                on_path = any(g[: len(child)] == child for g in good)
                ax.plot([d, d + 1], [y, ys[child]], color="0.15" if on_path else "0.7",
                        lw=1.6 if on_path else 0.9, zorder=1)  # fmt: skip
    leaf_by_sigma = {leaf.sigma: leaf for leaf in leaves}
    for node, y in ys.items():
        d = len(node) - 1
        text = r"$\alpha^*$" if node[-1] > 0 else r"$\alpha_c^*$"
        leaf = leaf_by_sigma.get(node)
        if leaf is None:
            face = "white"
        else:
            face = "tab:green" if leaf.equilibria else ("gold" if leaf.family else "0.85")
        ax.text(d, y, text, ha="center", va="center", fontsize=10, zorder=3,
                bbox={"boxstyle": "circle,pad=0.3", "fc": face, "ec": "black", "lw": 1.0},
                gid="leaf" if leaf is not None else "node")  # fmt: skip
    for leaf in leaves:
        label = f"$\\sigma$={_sigma_text(leaf.sigma)}  M={leaf.M}:  {leaf.summary()}"
        if leaf.equilibria and leaf.note:
            label += f"  ({leaf.note})"
        ax.text(n - 1 + 0.3, ys[leaf.sigma], label, ha="left", va="center", fontsize=8.5,
                color="black" if leaf.gives_equilibrium else "0.45",
                gid="leaf-label")  # fmt: skip
    for d in range(n):
        ax.text(d, L - 0.35, f"agent {d + 1}", ha="center", va="bottom", color="tab:blue",
                fontsize=9)  # fmt: skip
    ax.set_xlim(-0.4, n - 1 + 6.2 / 1.4)
    ax.set_ylim(-0.7, L + 0.1)
    ax.set_axis_off()
    handles = [
        Line2D([], [], marker="o", ls="none", mfc="tab:green", mec="black", ms=9,
               label="branch gives an equilibrium"),
        Line2D([], [], marker="o", ls="none", mfc="0.85", mec="black", ms=9,
               label="no equilibrium"),
    ]  # fmt: skip
    ax.legend(handles=handles, loc="lower left", fontsize=8, framealpha=0.9)
    alphas = ", ".join(f"{a:.4g}" for a in params.alpha)
    ax.set_title(
        f"Figure 3: the solutions of equation (27), $\\alpha_c^* = \\pi - \\alpha^*$; "
        f"{len(distinct)} circling equilibria\n"
        f"n = {n}, $\\alpha_i$ = {alphas}, $\\alpha_0$ = {params.alpha0:.4g}, "
        f"$\\lambda$ = {params.lam:g}, $\\mu$ = {params.mu_common:g}",
        fontsize=9,
    )
    values, meanings = nums.freeze()
    return FigureResult(
        name="binary-tree",
        label="fig:tree_1",
        title="The binary tree of Theorem 1: which branches give a circling equilibrium",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=display_source(scen),
        caption=(
            "Graphical representation of all possible solutions of equation (27), where "
            "alpha_c* = pi - alpha*; each branch that gives a circling equilibrium is labelled "
            "with its sigma and the m of each equilibrium (Theorem 1)."
        ),
    )
