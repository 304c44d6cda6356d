"""
The solution tree of Theorem 1
==============================

Setting the shape dynamics to rest leaves two choices per agent,
kappa_{i+1} - alpha_{i+1} = kappa_i - alpha_i or pi - (kappa_i - alpha_i): a binary tree
(``fig:tree_1``). Here for the first four agents of Figure 2's law; each branch that gives a
circling equilibrium is marked with its sign pattern sigma and the m of each equilibrium. The
branches with 2M = n give none: the cycle closure does not fix alpha* there.
"""

from beaconpursuit.theory.equilibria import find_equilibria
from beaconpursuit.views.figures import build_figure, tree_params

tree = build_figure("binary-tree", n=4)
for key, value in tree.numbers.items():
    if key.startswith("leaf"):
        print(f"{key}: {value}")

# %%
# The tree holds every equilibrium ``find_equilibria`` enumerates, each once.

print(tree.numbers["equilibria"], len(find_equilibria(tree_params(None, 4), branch="all")))
