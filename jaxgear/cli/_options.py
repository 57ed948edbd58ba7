"""The commands and their options: each command lists and takes only what it uses."""

import argparse

COMMANDS = {
    "paper": "the paper's case: both meshes' stiffness, the ring mesh against sleeve thickness (Fig. 7), "
    "the compliance budget and Table II beside the paper's (default; the paper preset only)",
    "init": "write a design FILE to edit (default stage.toml; the paper's stage, or --design's, with --set "
    "applied): every key with a comment giving its units, rule and default; it never overwrites a file",
    "run": "the main job for any design FILE: mesh stiffness, ring, modes, load sharing (periodic orbit, "
    "Fig. 8), compliance budget, figures",
    "stiffness": "time-varying mesh stiffness of both meshes (N/m), Fig. 7's rigid and flexible ring",
    "ring": "ring-planet mesh against sleeve thickness (the paper's Fig. 7 thicknesses the rim takes) and the "
    "compliance budget",
    "modes": "natural frequencies (Hz) and mode kinds, meshes at their cycle-mean stiffness",
    "simulate": "the periodic steady state: load-sharing coefficients of both meshes, each planet over time "
    "(Fig. 8)",
    "sensitivity": "d(coefficients)/d(parameters) by forward-mode AD, physical units and elasticities",
    "sweep": "coefficients over the sleeve thickness (the paper's range, up to the rim's thickness; --points), "
    "saved as CSV and NPZ",
    "campbell": "natural frequencies (Hz) against input speed (rpm) with the mesh-harmonic and bolt-passing "
    "lines and their crossings",
    "speed": "coefficients and dynamic factors against input speed (--rpm MIN MAX, --points), resonances flagged",
    "optimise": "design of the sleeve thickness within --bounds MIN MAX (mm): the smallest internal "
    "coefficient, optionally keeping the ring-mesh stiffness of a --min-stiffness-at T (mm) sleeve",
    "tolerance": "Monte Carlo load sharing over manufacturing tolerances (--tolerance FIELD_um=uniform:W, "
    "--samples N, --seed S): mean, std, p95, p99, max of both coefficients",
    "design": "constrained design over several parameters (--vary NAME_mm=MIN:MAX, repeatable; default "
    "sleeve thickness over the paper's range, up to the rim's thickness, and height 40-100 mm): the smallest --objective (a coefficient, or its "
    "--robust Q quantile over the --tolerance distribution) under --sleeve-stress-max / --rim-stress-max "
    "(MPa), --deflection-max (um) and --min-stiffness-at T (mm) limits, with every constraint's value, "
    "multiplier and activity; --front N adds the Pareto front against the sleeve mass (N points)",
}


# --------------------------------------------------------------------------- the command line


# The options each command takes beside the general ones (GENERAL): a command lists only what
# it uses.
GENERAL = ("--design", "--set", "--json", "--out", "--sleeve-thickness", "--ring-model", "--no-cache")
SOLVER = ("--steps-per-period", "--saves-per-period")
# `init` builds a design and writes it: the general options that build one, and --json.
INIT = ("--design", "--set", "--json", "--sleeve-thickness", "--ring-model")
TAKES: dict[str, tuple[str, ...]] = {
    "init": (),
    "paper": ("--n",),
    "run": ("--n",),
    "stiffness": ("--n",),
    "ring": ("--n",),
    "modes": (),
    "simulate": (),
    "sensitivity": (),
    "sweep": ("--points", *SOLVER),
    "campbell": ("--rpm", "--points", "--harmonics"),
    "speed": ("--rpm", "--points", "--harmonics"),
    "optimise": ("--bounds", "--min-stiffness-at", "--starts", "--max-evaluations", *SOLVER),
    "tolerance": ("--tolerance", "--samples", "--seed", *SOLVER),
    "design": (
        "--vary",
        "--objective",
        "--robust",
        "--robust-samples",
        "--tolerance",
        "--seed",
        "--sleeve-stress-max",
        "--rim-stress-max",
        "--deflection-max",
        "--min-stiffness-at",
        "--front",
        "--starts",
        "--max-evaluations",
        *SOLVER,
    ),
}
# What `jaxgear` with no command (the paper's case) takes, before or after a command's name.
TOP = (*GENERAL, *TAKES["paper"])


def option_parser(flags: tuple[str, ...], top: bool) -> argparse.ArgumentParser:
    # The options `flags`. A subcommand's copy of an option the top level has too gets no default of
    # its own (SUPPRESS), so `jaxgear --json modes` keeps its --json.
    common = argparse.ArgumentParser(add_help=False)

    def d(value):
        return value if top or flag not in TOP else argparse.SUPPRESS

    flag = "--design"
    if flag in flags:
        common.add_argument(
            "--design", metavar="FILE", default=d(None), help="a TOML design file (default: the paper preset)"
        )
    flag = "--set"
    if flag in flags:
        common.add_argument(
            "--set",
            metavar="KEY=VALUE",
            action="append",
            default=d([]),
            help="override a design value in file units, e.g. --set sleeve_thickness_mm=9 or "
            "--set sun.mass_kg=10 (repeatable; keys in docs/design_files.md)",
        )
    flag = "--json"
    if flag in flags:
        common.add_argument(
            "--json",
            action="store_true",
            default=d(False),
            help="print the results as JSON on stdout, nothing else",
        )
    flag = "--out"
    if flag in flags:
        common.add_argument(
            "--out", default=d("jaxgear-out"), help="folder for figures and CSV (default: jaxgear-out)"
        )
    flag = "--n"
    if flag in flags:
        common.add_argument(
            "--n", type=int, default=d(400), help="grid points per mesh cycle (stiffness, ring)"
        )
    flag = "--sleeve-thickness"
    if flag in flags:
        common.add_argument("--sleeve-thickness", type=float, default=d(None), help="sleeve thickness in mm")
    flag = "--ring-model"
    if flag in flags:
        common.add_argument(
            "--ring-model",
            choices=("solid", "paper"),
            default=d(None),
            help="the flexible ring's model: 'solid' (the preset's; rim, sleeve and bolted flange as a solid of "
            "revolution, validated against the 3-D finite-element reference) or 'paper' (the paper's in-plane "
            "rings)",
        )
    flag = "--rpm"
    if flag in flags:
        common.add_argument(
            "--rpm",
            type=float,
            nargs=2,
            default=d((300.0, 3000.0)),
            metavar=("MIN", "MAX"),
            help="input-speed range in rpm (speed: MIN > 0; campbell: MIN >= 0)",
        )
    flag = "--harmonics"
    if flag in flags:
        common.add_argument(
            "--harmonics",
            type=int,
            default=d(None),
            help="mesh harmonics drawn and searched (default: 3, or the number of planets if more: "
            "the rotational modes are excited at multiples of it)",
        )
    flag = "--points"
    if flag in flags:
        common.add_argument(
            "--points", type=int, default=d(16), help="designs or speeds (sweep, speed, campbell)"
        )
    flag = "--steps-per-period"
    if flag in flags:
        common.add_argument(
            "--steps-per-period",
            type=int,
            default=d(None),
            help="solver steps per mesh period (default: from the stage's fastest mode, at least 128)",
        )
    flag = "--saves-per-period"
    if flag in flags:
        common.add_argument(
            "--saves-per-period", type=int, default=d(64), help="saved points per mesh period"
        )
    flag = "--bounds"
    if flag in flags:
        common.add_argument(
            "--bounds",
            type=float,
            nargs=2,
            default=d(None),
            metavar=("MIN", "MAX"),
            help="sleeve-thickness bounds in mm (default: the paper's range, up to the stage's rim thickness)",
        )
    flag = "--min-stiffness-at"
    if flag in flags:
        common.add_argument(
            "--min-stiffness-at",
            type=float,
            default=d(None),
            metavar="T",
            help="optimise, design: keep the ring-mesh stiffness at least that of a T mm sleeve (default: no limit)",
        )
    flag = "--tolerance"
    if flag in flags:
        common.add_argument(
            "--tolerance",
            action="append",
            default=d([]),
            metavar="FIELD_UNIT=DIST:WIDTH",
            help="a tolerance of an error field, e.g. pin_tangential_um=uniform:20 (half width) or "
            "ring_mesh_error_um=normal:2 (standard deviation); units um or deg; repeatable (tolerance; "
            "default: both pin-hole errors uniform within 20 um)",
        )
    flag = "--samples"
    if flag in flags:
        common.add_argument("--samples", type=int, default=d(256), help="Monte Carlo samples (tolerance)")
    flag = "--vary"
    if flag in flags:
        common.add_argument(
            "--vary",
            action="append",
            default=d([]),
            metavar="NAME=MIN:MAX",
            help="design: a variable and its bounds, a parameter name in SI or with a unit suffix, e.g. "
            "sleeve_thickness_mm=3:18 (repeatable; default: the sleeve thickness over the paper's range, up to the rim's "
            "thickness, and sleeve_height_mm=40:100)",
        )
    flag = "--objective"
    if flag in flags:
        common.add_argument(
            "--objective",
            default=d("internal"),
            help="design: the coefficient to minimise (internal, external, mean_based_internal, ...; default "
            "internal) or sleeve_mass",
        )
    flag = "--robust"
    if flag in flags:
        common.add_argument(
            "--robust",
            type=float,
            default=d(None),
            metavar="Q",
            help="design: minimise the Q quantile (e.g. 0.95) of the coefficient over the --tolerance "
            "distribution, --robust-samples draws per evaluation (default: the nominal coefficient)",
        )
    flag = "--robust-samples"
    if flag in flags:
        common.add_argument(
            "--robust-samples",
            type=int,
            default=d(8),
            help="design: draws per evaluation of --robust (default 8)",
        )
    flag = "--sleeve-stress-max"
    if flag in flags:
        common.add_argument(
            "--sleeve-stress-max",
            type=float,
            default=d(None),
            metavar="MPA",
            help="design: sleeve stress limit (MPa)",
        )
    flag = "--rim-stress-max"
    if flag in flags:
        common.add_argument(
            "--rim-stress-max",
            type=float,
            default=d(None),
            metavar="MPA",
            help="design: rim stress limit (MPa)",
        )
    flag = "--deflection-max"
    if flag in flags:
        common.add_argument(
            "--deflection-max",
            type=float,
            default=d(None),
            metavar="UM",
            help="design: ring deflection limit along the line of action (um, nominal mesh force)",
        )
    flag = "--front"
    if flag in flags:
        common.add_argument(
            "--front",
            type=int,
            default=d(None),
            metavar="N",
            help="design: also the Pareto front of the objective against the sleeve mass, N >= 3 points",
        )
    flag = "--starts"
    if flag in flags:
        common.add_argument(
            "--starts",
            type=int,
            default=d(None),
            help="optimise, design: start points of each solve, solved side by side, the best kept "
            "(default: 4 for optimise, whose coefficient has local minima in the thickness; 1 for design)",
        )
    flag = "--max-evaluations"
    if flag in flags:
        common.add_argument(
            "--max-evaluations",
            type=int,
            default=d(120),
            help="optimise, design: evaluations allowed per solve (each one load-sharing solve with its derivative)",
        )
    flag = "--seed"
    if flag in flags:
        common.add_argument("--seed", type=int, default=d(0), help="random seed (tolerance)")
    flag = "--no-cache"
    if flag in flags:
        common.add_argument(
            "--no-cache",
            action="store_true",
            default=d(False),
            help="do not use JAX's persistent compilation cache (default: on, in the user cache directory; "
            "JAXGEAR_NO_CACHE=1 turns it off too)",
        )
    return common


def parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxgear",
        description="Command-line interface: `jaxgear [command] [options]` (default: the paper's case). "
        "Units: as in each key's name; SI elsewhere.",
        parents=[option_parser(TOP, top=True)],
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, text in COMMANDS.items():
        flags = INIT if name == "init" else (*GENERAL, *TAKES[name])
        options = option_parser(flags, top=False)
        p = sub.add_parser(name, parents=[options], help=text, description=text)
        if name == "run":
            p.add_argument("file", metavar="FILE", help="the design file")
        if name == "init":
            p.add_argument("file", metavar="FILE", nargs="?", default="stage.toml", help="where to write it")
    return parser
