"""`python -m jaxgear.cli`."""

from ._run import main

raise SystemExit(main())
