"""The ``cradle`` console script (and ``python -m stokes_cradle``): loads the command line
(:mod:`stokes_cradle.runners.cli`) and runs it.  A Ctrl-C while those modules load, before
:func:`stokes_cradle.runners.cli.main` has installed its signal handlers
(:mod:`stokes_cradle.runners.process`), is the same one line and exit status 130 as one
later, never a traceback, and with ``--json`` the same one JSON object (status
"interrupted").  Only the standard library's ``sys`` is imported here up front.
"""
from __future__ import annotations

import sys

EXIT_SIGINT = 130  #: 128 + SIGINT, as stokes_cradle.runners.process


def report_interrupted(argv: list[str], exc: KeyboardInterrupt) -> int:
    """The one line, and the JSON object that ``--json`` asks for, of an interruption that
    came before :func:`stokes_cradle.runners.cli.main` could report it itself: exit 130,
    or 143 for a SIGTERM once cli.main's handlers turn it into an interruption."""
    print("cradle: interrupted", file=sys.stderr)
    code, name = getattr(exc, "exit_code", EXIT_SIGINT), getattr(exc, "name", "SIGINT")
    if "--json" in argv:
        try:
            import json

            from stokes_cradle.runners.cli_parser import COMMANDS
            from stokes_cradle.runners.json_out import interrupted_record

            command = next((a for a in argv if a in COMMANDS), "cradle")
            print(json.dumps(interrupted_record(command, name, code)), flush=True)
        except (ImportError, OSError, KeyboardInterrupt):
            pass  # a half-imported module, a closed stdout, a second signal: the line stands
    return code


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        from stokes_cradle.runners.cli import main as cli_main
    except KeyboardInterrupt as exc:
        return report_interrupted(args, exc)
    try:
        return cli_main(args)
    except KeyboardInterrupt as exc:  # in the instants around cli.main's installing or restoring its handlers
        from stokes_cradle.runners.cli import REPORTING

        if REPORTING["interruptions"]:  # cli.main had reported (or written its object): the line only
            print("cradle: interrupted", file=sys.stderr)
            return getattr(exc, "exit_code", EXIT_SIGINT)
        return report_interrupted(args, exc)


if __name__ == "__main__":
    sys.exit(main())
