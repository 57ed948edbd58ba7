"""Gears: material, involute gear, planetary set and phasing, contact path, tooth and mesh stiffness."""
