"""The ``asgen`` command line: parse, build options, call the stages, write files.

Every error asgen raises on purpose (``AsgenError``) ends the command with one line on
standard error and exit code 2; nothing is written unless the whole command succeeded.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn
from rich.table import Table

from asgen.errors import AsgenError

app = typer.Typer(
    name="asgen",
    help="Assembly sequences a robot can execute, from an assembled 3D CAD model.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
out = Console(highlight=False)
err = Console(stderr=True, highlight=False)

ProgressCallback = Callable[[str, int, int], None]


@contextlib.contextmanager
def progress_bar() -> Iterator[ProgressCallback]:
    """Yield a ``progress(stage, done, total)`` callback drawing one bar per stage on stderr."""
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


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so no partial file is left."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _print_warnings(warnings: tuple[str, ...], limit: int = 12) -> None:
    for line in warnings[:limit]:
        err.print(f"[yellow]warning:[/] {line}", soft_wrap=True)
    if len(warnings) > limit:
        err.print(f"[yellow]warning:[/] ... and {len(warnings) - limit} more (see the JSON output)")


@app.command()
def relations(
    model: Annotated[Path, typer.Argument(help="A folder of part meshes, or one CAD file.")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Where to write relations.json.")
    ] = Path("relations.json"),
    up: Annotated[
        str | None, typer.Option(help="Up axis of the model (+x..-z); found when not given.")
    ] = None,
    contact_tolerance: Annotated[
        float | None, typer.Option(help="Contact distance in model units.")
    ] = None,
) -> None:
    """Compute the part-pair relations of MODEL and write relations.json."""
    from asgen.model import load_assembly
    from asgen.relations import RelationOptions, compute_relations
    from asgen.relations.io import relations_to_json

    start = time.perf_counter()
    assembly = load_assembly(model)
    options = RelationOptions(up=up, contact_tolerance=contact_tolerance)
    with progress_bar() as progress:
        rel = compute_relations(assembly, options, progress=progress)
    write_atomically(output, relations_to_json(rel))
    _print_warnings(assembly.warnings + rel.warnings)
    print_relations_summary(rel, time.perf_counter() - start)
    out.print(f"wrote {output}")


def print_relations_summary(rel: object, seconds: float) -> None:
    """Print the summary of a ``Relations`` value: parts, contacts, insertions, overlaps, up."""
    import numpy as np

    from asgen.directions import AXES
    from asgen.relations import Relations

    if not isinstance(rel, Relations):
        raise TypeError("expected Relations")
    n = rel.n
    upper = np.triu(np.ones((n, n), bool), 1)
    table = Table(title="relations", show_header=False, box=None)
    table.add_row("parts", str(n))
    table.add_row("pairs in contact", str(int((rel.contact & upper).sum())))
    insertions = [
        f"{rel.names[i]} into {rel.names[j]} along {AXES[rel.insertion_axis[i, j]]}"
        for i, j in np.argwhere(rel.insertion)
    ]
    table.add_row("insertions found", str(len(insertions)))
    for line in insertions:
        table.add_row("", line)
    overlaps = [
        (float(rel.overlap[i, j]), rel.names[i], rel.names[j])
        for i, j in np.argwhere((rel.overlap > 0) & upper)
    ]
    table.add_row("overlapping pairs", str(len(overlaps)))
    for depth, a, b in sorted(overlaps, reverse=True):
        table.add_row("", f"{a} / {b}: {depth:.3g} {rel.units}")
    for d in rel.deformations:
        what = f"{d.kind} ({d.kind_source})"
        if d.kind == "ring":
            what += (
                f", factor {d.factor:.3g}, frees {' '.join(d.freed)}"
                if d.factor is not None
                else ", no factor frees it"
            )
        table.add_row(f"deformable {d.part}", what)
    table.add_row("up axis (model)", rel.frame.up)
    table.add_row(
        "tolerances",
        f"contact {rel.contact_tolerance:.3g} {rel.units}, "
        f"penetration {rel.penetration_tolerance:.3g} {rel.units}",
    )
    stages = ", ".join(f"{stage} {t:.2f}s" for stage, t in rel.timings)
    table.add_row("time", f"{seconds:.2f} s" + (f" ({stages})" if stages else ""))
    out.print(table)


@app.callback()
def _root() -> None:
    """Assembly sequences a robot can execute, from an assembled 3D CAD model."""


def main() -> None:
    """Run the command line; asgen's own errors end it with one line and exit code 2."""
    try:
        app()
    except AsgenError as error:
        err.print(f"[red]error:[/] {error}", soft_wrap=True, markup=False)
        sys.exit(2)
