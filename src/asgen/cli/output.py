"""What a command prints and writes: consoles, progress bars, warnings, JSON, files.

``terminal`` applies ``--quiet`` and ``--json`` to everything printed here; ``write_files``
writes a command's files all together or none.
"""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn
from rich.text import Text

from asgen.errors import shorten_quoted
from asgen.runtime import publish
from asgen.vocabulary import Progress as ProgressCallback

# Piped output (a log, a CI run) gets room for the tables instead of the 80-column default.
out = Console(highlight=False, width=None if sys.stdout.isatty() else 120)
err = Console(stderr=True, highlight=False, width=None if sys.stderr.isatty() else 120)


@dataclass
class _Terminal:
    """What the running command may print: ``--quiet`` silences all but errors."""

    quiet: bool = False


_TERMINAL = _Terminal()


def _no_progress(stage: str, done: int, total: int) -> None:
    """Draw nothing: the progress callback of ``--quiet``."""


@contextlib.contextmanager
def terminal(quiet: bool = False, as_json: bool = False) -> Iterator[None]:
    """Within the block, print as ``--quiet`` and ``--json`` ask.

    ``quiet``: no progress bars, tables or warnings (errors still go to stderr).
    ``as_json``: nothing on stdout but the one JSON object the command prints itself.
    """
    before = (_TERMINAL.quiet, out.quiet)
    _TERMINAL.quiet = quiet
    out.quiet = quiet or as_json
    try:
        yield
    finally:
        _TERMINAL.quiet, out.quiet = before


@contextlib.contextmanager
def progress_bar() -> Iterator[ProgressCallback]:
    """Yield a ``progress(stage, done, total)`` callback drawing one bar per stage on stderr.

    Under ``--quiet`` (``terminal``) the callback draws nothing.
    """
    if _TERMINAL.quiet:
        yield _no_progress
        return
    columns = (
        TextColumn("{task.description:<22}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
    )
    tasks: dict[str, TaskID] = {}
    with Progress(*columns, console=err, transient=True) as bar:

        def report(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=max(total, 1))
            bar.update(tasks[stage], completed=done, total=max(total, 1))

        yield report


def write_files(files: dict[Path, str | bytes]) -> None:
    """Write every ``{path: text or bytes}`` or none (``asgen.runtime.publish``): one folder's.

    Files get the usual permissions (``0o666`` less the umask). A path that cannot be written
    is an ``AsgenError`` naming it, and nothing is changed.
    """
    folders = {path.parent for path in files}
    if len(folders) != 1:
        raise ValueError(f"write_files publishes into one folder, got {sorted(map(str, folders))}")
    publish(folders.pop(), {path.name: text for path, text in files.items()})


def print_warnings(warnings: tuple[str, ...], limit: int = 4) -> None:
    """Print the first warnings; all of them are kept in relations.json ("warnings")."""
    if _TERMINAL.quiet:
        return
    for line in warnings[:limit]:
        err.print(Text.assemble(("warning: ", "yellow"), shorten_quoted(line)), soft_wrap=True)
    if len(warnings) > limit:
        err.print(
            Text.assemble(
                ("warning: ", "yellow"),
                f'... and {len(warnings) - limit} more, all listed under "warnings" in '
                "relations.json",
            ),
            soft_wrap=True,
        )


def warn(text: str) -> None:
    """Print one warning line on stderr (nothing under ``--quiet``)."""
    if not _TERMINAL.quiet:
        err.print(Text.assemble(("warning: ", "yellow"), shorten_quoted(text)), soft_wrap=True)


def print_json(data: dict[str, Any]) -> None:
    """Print ``data`` as one line of JSON on stdout (bypassing the silenced console)."""
    sys.stdout.write(json.dumps(data, ensure_ascii=False, allow_nan=False) + "\n")
    sys.stdout.flush()
