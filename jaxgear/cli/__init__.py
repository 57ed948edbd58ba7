"""Command-line interface: `jaxgear [command] [options]` (default: the paper's case).

Every command takes a design (`--design FILE`, default the paper preset),
`--set key=value` overrides in the file's units, `--json` (results on
stdout as JSON, nothing else there) and `--out DIR` (figures with their data
as CSV). Exit codes: 0 done, 1 a solve failed (its status message printed),
2 bad input (one line naming the key). Files are written only when the
command succeeds. x64 is turned on here (the library itself never flips
global JAX config).
"""

from ._run import main as main

__all__ = ["main"]
