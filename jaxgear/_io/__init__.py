"""Design files: a `PlanetarySystem` (or a `LumpedStage`) as TOML, with the units in the key names.

A design file has one section per member (`[sun]`, `[planet]`, `[ring]`,
`[carrier]`) holding its gear and its lumped-parameter values, and sections
for the rest (`[stage]`, `[material]`, `[ring_structure]`, `[operating]`,
`[errors]`); every key ends in its unit (`module_mm`, `pressure_angle_deg`,
`input_speed_rpm`, `sleeve_thickness_mm`, `pin_tangential_um`, ...; no
suffix for a dimensionless value). A key may be written in any unit its
quantity takes (`sleeve_thickness_m = 0.006` for `sleeve_thickness_mm = 6`).
`docs/design_files.md` lists every key.

Exact round trip: `load_design(save_design(system))` equals `system` leaf by
leaf, bit for bit (`units.py`). Modules: `units` (units and exact decimals),
`keys` (sections and keys, from the fields' declarations), `read`, `write`,
`overrides` (`--set`, `--vary`), `tables` (the docs' tables).
"""
