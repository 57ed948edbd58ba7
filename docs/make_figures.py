"""Regenerate the command line's figures shown in docs/cli.md (docs/images/).

Run: `.venv/bin/python docs/make_figures.py` (several minutes: each command compiles its solves).
Each command runs on the built-in paper stage, as a user would, into a scratch folder; its
figures are copied into docs/images/.
"""

import pathlib
import shutil
import subprocess
import sys
import tempfile

IMAGES = pathlib.Path(__file__).resolve().parent / "images"
COMMANDS = {
    "paper": (
        ["paper"],
        ["mesh_stiffness.png", "tooth_profiles.png", "sleeve_study.png", "compliance_budget.png"],
    ),
    "simulate": (["simulate"], ["load_sharing.png"]),
    "campbell": (["campbell", "--rpm", "0", "3300", "--points", "34"], ["campbell.png"]),
    "speed": (["speed", "--rpm", "300", "3300", "--points", "16"], ["speed_sweep.png"]),
    "sweep": (["sweep", "--points", "8"], ["sweep.png"]),
}


def main() -> int:
    IMAGES.mkdir(exist_ok=True)
    jaxgear = pathlib.Path(sys.executable).with_name("jaxgear")
    for name, (args, figures) in COMMANDS.items():
        with tempfile.TemporaryDirectory() as scratch:
            subprocess.run([str(jaxgear), *args, "--out", scratch], check=True, stdout=subprocess.DEVNULL)
            for figure in figures:
                shutil.copy(pathlib.Path(scratch) / figure, IMAGES / figure)
                print(f"{name}: docs/images/{figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
