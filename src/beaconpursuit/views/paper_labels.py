r"""The paper's LaTeX labels and the names a reader of the paper sees: ``Theorem 2``, ``(22)``.

Docstrings cite the paper by its labels (reference for developers); what reaches the screen
(reports, figure captions, command output) names the same things as the printed paper does.
Theorems, the proposition, corollaries, remarks and figures are numbered in the order of the
source, each kind on its own counter; equations as LaTeX numbers them (one number per
``equation``, one per row of an ``align`` without ``\nonumber``, ``subnumcases`` as 28a, 28b).

Examples
--------
>>> PAPER_NAMES["THM:MAIN_Stability"], PAPER_NAMES["positive_2"]
('Theorem 2', 'equation (22)')
>>> in_words("the conditions `Proposition_4` and fig:tree_1")
'the conditions equation (24) and Figure 3'
"""

from __future__ import annotations

import re
import types
from collections.abc import Mapping

__all__ = ["PAPER_NAMES", "in_words"]

PAPER_NAMES: Mapping[str, str] = types.MappingProxyType(
    {
        "sec:Intro": "Section 1",
        "sec:Model": "Section 2",
        "Explicit_MODEL": "equation (1)",
        "Scalar_Shape_DEFN": "equation (2)",
        "FINAL_Constraint_1": "equation (3)",
        "FINAL_Constraint_2": "equation (4)",
        "Scalar_Shapes": "Figure 1",
        "sec:CL_Dyna": "Section 3",
        "u_i_top_level": "equation (5)",
        "u_CB_i": "equation (6)",
        "u_Beacon_i": "equation (7)",
        "u_i_shape": "equation (8)",
        "CL_dynamics_n_simplified": "equation (9)",
        "sec:Rel_EQ_exist": "Section 4",
        "eq_kappa_i_ib": "equation (10)",
        "2nd_One": "equation (11)",
        "3rd_One": "equation (12)",
        "theta_soln": "equation (13)",
        "eqn:gammaDefn": "equation (14)",
        "eq_gamma_constant": "equation (15)",
        "relationship_agentbeacon_distances": "equation (16)",
        "kappa_ib_soln": "equation (17)",
        "fig:circling": "Figure 2",
        "1st_One": "equation (18)",
        "eq_rho_i": "equation (19)",
        "eq_rho_ib_equidistant": "equation (20)",
        "positive_1": "equation (21)",
        "positive_2": "equation (22)",
        "prop:existenceProp": "Theorem 1",
        "Prop_4_cond_on_M": "equation (23)",
        "Proposition_4": "equation (24)",
        "alpha_star_soln": "equation (25)",
        "eqn:equilibriumValuesFromTheorem": "equation (26)",
        "angle_condition_n": "equation (27)",
        "Solution_normal": "equation (28a)",
        "Solution_abnormal": "equation (28b)",
        "Closure_Bye_Product_1": "equation (29)",
        "cond_on_alpha_star": "equation (30)",
        "fig:tree_1": "Figure 3",
        "CoNd__2": "equation (31)",
        "remark:leftbranch": "Remark 3",
        "alpha_soln_special_case": "equation (32)",
        "sec:Local_Stability": "Section 5",
        "D_i_defn": "equation (35)",
        "Lemma_A_hat_SPECTRUM": "Proposition 1",
        "P_k_Char_Poly": "equation (36)",
        "abcd_DEFN": "equation (37)",
        "Char_Poly_k_Factor": "equation (38)",
        "poly_CoEff_Defn": "equation (39)",
        "THM:MAIN_Stability": "Theorem 2",
        "NeCeSSaRy_CONDn_MAIN": "equation (40)",
        "sec:Pure_Shape": "Section 6",
        "fig:pureShapeTrajectories": "Figure 4",
        "FINAL_Constraint_NewVars_1": "equation (44)",
        "FINAL_Constraint_NewVars_2": "equation (45)",
        "eqn:kappaTildeConstraint": "equation (47)",
        "eqn:Kappa_Tilde_to_Kappa": "equation (48)",
        "eqn:kappaPlusInTermsOfKappaTilde": "equation (49)",
        "eqn:PhiPsiDefn": "equation (50)",
        "CL_dynamics_n_shape3": "equation (51)",
        "eqn:tilde_rho_equilibrium_condition1b": "equation (52)",
        "eqn:tilde_rho_equilibrium_condition2": "equation (53)",
        "eqn:tilde_rho_equilibrium_condition3": "equation (54)",
        "eqn:PhiDefn": "equation (56)",
        "eqn:psiEquilibrium1": "equation (57)",
        "eqn:PhiEquation1": "equation (58)",
        "eqn:psiEquilibrium2": "equation (59)",
        "eqn:tilde_rho_equilibrium_condition4": "equation (60)",
        "eqn:phiDotZero": "equation (61)",
        "eqn:rhoBDotZero": "equation (62)",
        "eqn:phi1Equilibrium": "equation (64)",
        "eqn:rhoTildeExpression": "equation (65)",
        "eqn:equilibriumPhiKappaCondition": "equation (66)",
        "eqn:PhiEquilibriumCondition10": "equation (67)",
        "eqn:KappaEquilibriumCondition1": "equation (68)",
        "eqn:KappaEquilibriumCondition2": "equation (69)",
        "eqn:kappaPlusEquilibrium": "equation (70)",
        "eqn:psiEquilibrium3": "equation (71)",
        "eqn:PhiFinal": "equation (72)",
        "eqn:tilde_rho_equilibrium_condition5": "equation (73)",
        "eqn:tilde_rho_equilibrium_condition6": "equation (74)",
        "eqn:phiEquation2": "equation (75)",
        "eqn:phiEquation5": "equation (77)",
        "prop:invariantManifold": "Theorem 3",
        "eqn:invariantManifoldDefn": "equation (79)",
        "eqn:dynamics_on_manifold": "equation (80)",
        "sec:reducedDynamics": "Section 7",
        "eqn:rho_dynamics_on_manifold_reformulated": "equation (81)",
        "eqn:rho1_equilibrium": "equation (82)",
        "prop:invariantRegionReducedDynamics": "Theorem 4",
        "eqn:invarianceCondition": "equation (83)",
        "eqn:kappa1_dynamics_on_manifold_reformulated": "equation (86)",
        "eqn:gammaAlphaDefns": "equation (87)",
        "eqn:reducedDynamicsAsymptoteV": "the unnumbered derivative of V_{k,n} in Section 7",
        "fig:phasePortrait": "Figure 5",
    }
)
r"""Every ``\label`` of the paper -> what the printed paper calls it."""

_LABEL = re.compile(
    r"`?(?<![\w:])("
    + "|".join(re.escape(k) for k in sorted(PAPER_NAMES, key=len, reverse=True))
    + r")(?!\w)`?"
)


_TWICE = (
    # "Fig. `fig:tree_1`" -> "Figure 3", not "Fig. Figure 3"
    (re.compile(r"\b(?:Fig\.|Figure) (Figure \d+)"), r"\1"),
    (re.compile(r"\b(?:Sec\.|Section) (Section \d+)"), r"\1"),
    (re.compile(r"\bTheorems Theorem (\d+) and Theorem (\d+)"), r"Theorems \1 and \2"),
    (re.compile(r"\b(Theorem|Proposition|Remark|Corollary) (\1 \d+)"), r"\2"),
    (re.compile(r"\bequation (equation \()"), r"\1"),
)


def in_words(text: str) -> str:
    """``text`` with every paper label (backticked or bare) replaced by its printed name.

    Examples
    --------
    >>> in_words("Theorem `THM:MAIN_Stability` and the branches of Fig. `fig:tree_1`")
    'Theorem 2 and the branches of Figure 3'
    """
    text = _LABEL.sub(lambda m: PAPER_NAMES[m.group(1)], text)
    for pattern, repl in _TWICE:
        text = pattern.sub(repl, text)
    return text
