"""Integrating the closed-loop system: integrators, initial conditions, trajectories."""
