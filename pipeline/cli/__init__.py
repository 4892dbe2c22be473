"""The ``seamplan`` command line (typer). One module per command; ``main`` is the entry point.

Exit codes: :class:`pipeline.errors.ExitCode`. Errors print one line on stderr, no traceback
(``SEAMPLAN_DEBUG=1`` shows it).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys

import typer

from pipeline.cli.app import app
from pipeline.errors import ExitCode, SeamplanError

# Importing the command modules (every ``cmd_*.py`` here) registers their commands on `app`.
for _mod in sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name.startswith("cmd_")):
    importlib.import_module(f"{__name__}.{_mod}")


def _relative(message: str) -> str:
    """Paths inside the current folder as the user typed them (relative); others stay absolute."""
    here = os.getcwd()
    return message.replace(here + os.sep, "") if here != os.sep else message


def main() -> None:
    """Console-script entry point: run the app, turn project errors into one-line messages."""
    try:
        # Non-standalone typer *returns* the exit code of `typer.Exit(n)` and of Ctrl-C (130).
        rc = app(standalone_mode=False)
        if isinstance(rc, int) and rc:
            if rc == ExitCode.INTERRUPTED:
                print("seamplan: interrupted", file=sys.stderr)
            sys.exit(rc)
    except SeamplanError as err:
        if os.environ.get("SEAMPLAN_DEBUG"):
            raise
        print(f"seamplan: error: {_relative(str(err))}", file=sys.stderr)
        sys.exit(err.exit_code)
    except KeyboardInterrupt:
        print("seamplan: interrupted", file=sys.stderr)
        sys.exit(ExitCode.INTERRUPTED)
    except typer.Exit as e:
        sys.exit(e.exit_code)
    except typer.Abort:
        print("seamplan: aborted", file=sys.stderr)
        sys.exit(ExitCode.INTERRUPTED)
    except Exception as e:  # usage errors: typer vendors its own click, so accept both classes
        import click
        from typer._click.exceptions import ClickException as TyperClickException

        if isinstance(e, click.exceptions.ClickException | TyperClickException):
            e.show()
            sys.exit(e.exit_code)
        raise


__all__ = ["app", "main"]
