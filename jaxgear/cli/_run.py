"""Building the design from the file and `--set`, running the command, exit codes."""

import contextlib
import json
import pathlib
import sys

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser as a package
    import tomli as tomllib  # type: ignore[no-redef]

import jaxgear as jg
from jaxgear._io.read import read_design
from jaxgear._io.tables import design_template

from ._common import Output, SolveFailed, setup
from ._design import design_report, optimise_report
from ._dynamics import campbell_report, load_sharing_report, modes_report, operating_report, speed_report
from ._options import parser
from ._paper import paper_report
from ._ring import budget_report, sleeve_report
from ._stiffness import stiffness_report
from ._studies import sensitivity_report, sweep_report, tolerance_report


def build_design(args):
    """The design (a file's, else the paper's stage; --set and --sleeve-thickness applied) and the
    values the file left out that were filled in from the others (`jaxgear/_io/derived.py`)."""
    overrides = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set {item!r} is invalid: it must be KEY=VALUE, e.g. sleeve_thickness_mm=9")
        overrides[key.strip()] = value.strip()
    if args.sleeve_thickness is not None:
        overrides["sleeve_thickness_mm"] = repr(args.sleeve_thickness)
    if args.ring_model is not None:
        overrides["ring_structure.model"] = json.dumps(args.ring_model)
    design = args.file if args.command == "run" else args.design
    if design is not None:
        return read_design(design, overrides)
    return jg.override_design(jg.paper_system(), overrides), {}


def run_command(args, out: Output) -> dict:
    system, derived = build_design(args)
    command = args.command
    result: dict = {"command": command}
    if derived:
        result["filled_in"] = derived
        print("Left out of the design file, filled in (docs/design_files.md says how):")
        for key, value in derived.items():
            print(f"  {key:<40} {value:.6g}")
    lumped = isinstance(system, jg.LumpedStage)
    result["inputs"] = json.loads(json.dumps(design_inputs(system), default=float))
    if lumped and command not in ("run", "modes"):
        raise ValueError(f'{command}: a lumped design (kind = "lumped") has modes only; use run or modes')
    if command == "paper" and (args.design is not None or args.set):
        raise ValueError("paper: the paper's table runs on the paper preset only; use run FILE for a design")
    if command in ("paper", "stiffness", "run") and not lumped:
        result["stiffness"] = stiffness_report(system, out, args.n)
    if command in ("paper", "ring"):
        result["ring"] = sleeve_report(system, out, args.n)
    if command in ("paper", "ring", "run") and not lumped:
        result["budget"] = budget_report(system, out)
    if command in ("run", "modes"):
        result["modes"] = modes_report(system, out)
    if command in ("run", "simulate") and not lumped:
        result["operating_point"] = operating_report(system)
        result["load_sharing"] = load_sharing_report(system, out)
    if command == "paper" and isinstance(system, jg.PlanetarySystem):
        result["table_ii"] = paper_report(out, system.ring_structure.model.name)
    if command == "sensitivity":
        result["sensitivity"] = sensitivity_report(system)
    if command == "sweep":
        result["sweep"] = sweep_report(system, out, args.points, args.steps_per_period, args.saves_per_period)
        if any(s != 0 for s in result["sweep"]["status"]):
            print("some designs failed: their status codes are in the table", file=sys.stderr)
    if command == "optimise":
        result["optimise"] = optimise_report(system, out, args)
    if command == "tolerance":
        result["tolerance"] = tolerance_report(system, out, args)
    if command == "design":
        result["design"] = design_report(system, out, args)
    if command in ("campbell", "speed"):
        lo, hi = args.rpm
        least = "0 <= MIN" if command == "campbell" else "0 < MIN"
        if not ((0.0 <= lo if command == "campbell" else 0.0 < lo) and lo < hi) or args.points < 2:
            raise ValueError(
                f"--rpm {lo:g} {hi:g} --points {args.points} is invalid: need {least} < MAX (rpm) and "
                ">= 2 points"
            )
        harmonics = args.harmonics if args.harmonics is not None else max(3, system.n_planets)
        if harmonics < 1:
            raise ValueError(f"--harmonics {harmonics} is invalid: it must be >= 1")
        if command == "campbell":
            result["campbell"] = campbell_report(system, out, (lo, hi), args.points, harmonics)
        else:
            result["speed"] = speed_report(system, out, (lo, hi), args.points, harmonics)
    return result


def design_inputs(system) -> dict:
    return tomllib.loads(jg.design_to_toml(system))


def _failed(args, out: Output, message: str, kind: str, code: int) -> int:
    # The message on stderr; with --json also a JSON error object on stdout, for a script.
    out.discard()
    print(f"error: {message}", file=sys.stderr)
    if args.json:
        print(
            json.dumps(
                {"command": args.command, "error": {"kind": kind, "message": message, "exit_code": code}}
            )
        )
    return code


def init_command(args) -> int:
    """`jaxgear init [FILE]`: the design (the paper's stage, or --design's, --set applied) as a commented file."""
    path = pathlib.Path(args.file)
    try:
        if path.suffix.lower() != ".toml":
            raise ValueError(f"init: {path} is invalid: a design file is TOML, named .toml")
        if path.exists():
            raise ValueError(
                f"init: {path} exists: it is never overwritten (give another FILE, or remove it)"
            )
        system = build_design(args)[0]
        path.write_text(design_template(system, name=path.stem, source="jaxgear init"))
    except ValueError as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        if args.json:
            print(
                json.dumps(
                    {"command": "init", "error": {"kind": "invalid_input", "message": str(e), "exit_code": 2}}
                )
            )
        return 2
    if args.json:
        print(json.dumps({"command": "init", "files": [str(path)]}))
    else:
        print(f"wrote {path}: edit it, then jaxgear run {path}")
    return 0


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    args.command = args.command or "paper"
    if args.command == "init":
        setup(cache=False)  # float64 (the file's values read back exactly); nothing compiles
        return init_command(args)
    setup(cache=not args.no_cache)
    out = Output(pathlib.Path(args.out))
    # With --json the reports go to stderr and stdout holds the JSON alone.
    report = contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext()
    try:
        with report:
            result = run_command(args, out)
    except SolveFailed as e:
        return _failed(args, out, str(e), "solve_failed", 1)
    except ValueError as e:
        return _failed(args, out, " ".join(str(e).split()), "invalid_input", 2)
    except BaseException:
        out.discard()
        raise
    written = out.commit()
    result["files"] = written
    if args.json:
        print(json.dumps(result, indent=1, allow_nan=True))
    elif written:
        print(f"\nsaved {', '.join(written)}")
    return 0
