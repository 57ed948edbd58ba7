"""Ground layer: validation, type aliases, small numerics and the outcome codes.

Nothing here knows about gears; every other layer may use it.
"""
