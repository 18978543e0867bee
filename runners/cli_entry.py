"""The ``cradle`` console script (and ``python -m stokes_cradle``): loads the command line
(:mod:`stokes_cradle.runners.cli`) and runs it.  A Ctrl-C while those modules load, before
:func:`stokes_cradle.runners.cli.main` has installed its signal handlers
(:mod:`stokes_cradle.runners.process`), is the same one line and exit status 130 as one
later, never a traceback.  Only the standard library's ``sys`` is imported here.
"""
from __future__ import annotations

import sys

EXIT_SIGINT = 130  #: 128 + SIGINT, as stokes_cradle.runners.process


def main(argv: list[str] | None = None) -> int:
    try:
        from stokes_cradle.runners.cli import main as cli_main
    except KeyboardInterrupt:
        print("cradle: interrupted", file=sys.stderr)
        return EXIT_SIGINT
    try:
        return cli_main(argv)
    except KeyboardInterrupt:  # in the instant before cli.main's handlers are in place
        print("cradle: interrupted", file=sys.stderr)
        return EXIT_SIGINT


if __name__ == "__main__":
    sys.exit(main())
