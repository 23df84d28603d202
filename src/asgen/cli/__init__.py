"""The ``asgen`` command line: parse, build options, call the stages, write files.

Every error asgen raises on purpose (``AsgenError``) ends the command with one line on
standard error and exit code 2, as does running out of memory; nothing is written unless the
whole command succeeded, and then all its files together (``asgen.runtime.publish``). Ctrl-C
ends it at any moment with exit code 130 and nothing written. A numpy ``RuntimeWarning`` never
reaches the terminal as such: asgen avoids them, and any left is logged as one warning line.

This module holds the Typer ``app`` with its commands, ``main`` and the exit codes; the
commands live in their own modules: ``relations``, ``plan`` (``plan`` and ``demo``), ``check``,
``view``, ``cache`` and ``batch``, with what they share in ``options`` (the options several
commands take), ``output`` (what a command prints and writes), ``front`` and ``holds`` (the
printed summary of a plan).
"""

from __future__ import annotations

import sys

import typer
from rich.text import Text

from asgen.cli.batch import batch_command
from asgen.cli.cache import cache_app
from asgen.cli.check import check
from asgen.cli.output import err
from asgen.cli.plan import demo, plan_command
from asgen.cli.relations import relations_command
from asgen.cli.view import view
from asgen.errors import AsgenError, InfeasibleError, shorten_quoted
from asgen.interrupts import INTERRUPTED, honour_interrupts
from asgen.runtime import log_warnings

app = typer.Typer(
    name="asgen",
    help="Assembly sequences a robot can execute, from an assembled 3D CAD model.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
# In this order in ``asgen --help`` (a sub-app such as ``cache`` is listed after the commands).
app.command("relations")(relations_command)
app.command("plan")(plan_command)
app.command()(demo)
app.command()(check)
app.command()(view)
app.add_typer(cache_app, name="cache")
app.command("batch")(batch_command)


@app.callback()
def _root() -> None:
    """Assembly sequences a robot can execute, from an assembled 3D CAD model."""


def main() -> None:
    """Run the command line.

    Bad input ends it with one line and exit code 2 (so does running out of memory); a model
    with no feasible sequence with the sets of parts that lock each other (each with its
    cause) and the asgen.toml lines that would let the rest plan, and exit code 3; Ctrl-C with
    exit code 130, at any moment, with nothing written. Any other exception (an
    ``InternalError``: an invariant of asgen's own failed) is a bug: its traceback, a line
    asking to report it, and exit code 70 (``BUG``).
    """
    honour_interrupts()
    log_warnings(
        lambda text: err.print(Text.assemble(("warning: ", "yellow"), text), soft_wrap=True)
    )
    try:
        app()
    except InfeasibleError as error:
        head, colon, rest = shorten_quoted(str(error)).partition(":")  # "no ... sequence: ..."
        err.print(Text.assemble((head + colon, "red"), rest), soft_wrap=True)
        sys.exit(3)
    except AsgenError as error:
        err.print(Text.assemble(("error: ", "red"), shorten_quoted(str(error))), soft_wrap=True)
        sys.exit(2)
    except MemoryError:
        err.print(
            Text.assemble(
                ("error: ", "red"),
                "out of memory (nothing was written); give a smaller input or --population, "
                "or more memory",
            ),
            soft_wrap=True,
        )
        sys.exit(2)
    except KeyboardInterrupt:
        sys.exit(INTERRUPTED)
    except Exception as error:  # an invariant failed (InternalError) or asgen did not expect it
        report_bug(error)
        sys.exit(BUG)


BUG = 70
"""Exit code of a run ended by a bug in asgen (``sysexits`` ``EX_SOFTWARE``), not bad input."""


def report_bug(error: BaseException) -> None:
    """Print the traceback of ``error`` and say it is a bug in asgen, to report (stderr)."""
    import traceback

    traceback.print_exception(error, file=sys.stderr)
    err.print(
        Text.assemble(
            ("error: ", "red"),
            f"internal error, a bug in asgen and not in your input "
            f"({type(error).__name__}: {shorten_quoted(str(error))}); please report it with "
            "the traceback above and, if you can share it, the model",
        ),
        soft_wrap=True,
    )
