"""``asgen view``: write viewer.html for a plan.json and open it in a browser."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from asgen.cli.options import Quiet
from asgen.cli.output import out, progress_bar, terminal, write_files


def view(
    plan_file: Annotated[
        Path, typer.Argument(help="A plan.json written by asgen plan (relations.json beside it).")
    ],
    model: Annotated[
        Path | None,
        typer.Option(help="The model planned (default: model.path of the plan.json)."),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help="Where to write the viewer (default: beside plan)."),
    ] = None,
    no_open: Annotated[
        bool, typer.Option("--no-open", help="Write viewer.html, do not open a browser.")
    ] = False,
    quiet: Quiet = False,
) -> None:
    """Write viewer.html for a plan.json (the 3D viewer, offline) and open it in a browser."""
    from asgen.report.stage import plan_viewer

    with terminal(quiet):
        with progress_bar() as progress:
            page = plan_viewer(plan_file, model, progress)
        target = output if output is not None else plan_file.parent / "viewer.html"
        write_files({target: page.html})
        out.print(f"wrote {target} ({page.plans} plans of the front, model {page.model})")
        if not no_open:
            _open_in_browser(target)


def _open_in_browser(path: Path) -> None:
    """Open ``path`` in the user's browser (``webbrowser``); without one, say where it is."""
    import webbrowser

    try:
        browser = webbrowser.get()
    except webbrowser.Error:
        out.print(f"no browser found here: open {path} in one")
        return
    if not browser.open(path.resolve().as_uri()):
        out.print(f"the browser did not start: open {path} in one")
