"""Sections 2-3 of the paper: the agents, the attention graph, the law and the shape variables."""
