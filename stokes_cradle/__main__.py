"""``python -m stokes_cradle ...``: the ``cradle`` command (the same parser, exit codes and
``--json`` contract), for environments where the console script is not on PATH."""
import sys

from stokes_cradle.runners.cli_entry import main

if __name__ == "__main__":
    sys.exit(main())
