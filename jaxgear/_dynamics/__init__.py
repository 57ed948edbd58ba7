"""Dynamics: lumped matrices, the model, modes, time grid, transient and periodic solves, symmetry, Runge–Kutta."""
