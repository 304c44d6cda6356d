"""Sections 4-7 of the paper, executable: equilibria, stability, pure-shape manifolds."""
