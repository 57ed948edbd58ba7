"""Batched studies of many designs, speeds or samples: sweeps in chunks (over cores, devices and processes), tolerance studies, speed sweeps."""
