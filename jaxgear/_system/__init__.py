"""The system: member parameter sets, errors, `PlanetarySystem`, its mesh stiffness, presets, named parameters."""
