"""The ``seamplan`` command line (typer). One module per command; ``main`` is the entry point.

Exit codes: 0 success; 1 unexpected internal error; 2 bad input (spec, mesh, robot/tool files,
usage); 3 planning failed; 4 output could not be written/read; 5 ``verify`` found violations;
130 interrupted (Ctrl-C). Errors print one line on stderr, no traceback (``SEAMPLAN_DEBUG=1``
shows it).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys

import typer

from pipeline.cli.app import app
from pipeline.errors import SeamplanError

# Importing the command modules (every ``cmd_*.py`` here) registers their commands on `app`.
for _mod in sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name.startswith("cmd_")):
    importlib.import_module(f"{__name__}.{_mod}")


def main() -> None:
    """Console-script entry point: run the app, turn project errors into one-line messages."""
    try:
        # Non-standalone typer *returns* the exit code of `typer.Exit(n)` and of Ctrl-C (130).
        rc = app(standalone_mode=False)
        if isinstance(rc, int) and rc:
            if rc == 130:
                print("seamplan: interrupted", file=sys.stderr)
            sys.exit(rc)
    except SeamplanError as err:
        if os.environ.get("SEAMPLAN_DEBUG"):
            raise
        print(f"seamplan: error: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
    except KeyboardInterrupt:
        print("seamplan: interrupted", file=sys.stderr)
        sys.exit(130)
    except typer.Exit as e:
        sys.exit(e.exit_code)
    except typer.Abort:
        print("seamplan: aborted", file=sys.stderr)
        sys.exit(130)
    except Exception as e:  # usage errors: typer vendors its own click, so accept both classes
        import click
        from typer._click.exceptions import ClickException as TyperClickException

        if isinstance(e, click.exceptions.ClickException | TyperClickException):
            e.show()
            sys.exit(e.exit_code)
        raise


__all__ = ["app", "main"]
