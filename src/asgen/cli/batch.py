"""``asgen batch``: plan every model of a folder, one summary.csv row each."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.text import Text

from asgen.cli.options import (
    CacheDir,
    Generations,
    NoCache,
    Paper,
    PaperRule,
    Population,
    Precedence,
    Runs,
    Seed,
    plan_options,
)
from asgen.cli.output import err, out


def batch_command(
    models_dir: Annotated[
        Path,
        typer.Argument(
            help="A folder of models: model files, folders of part meshes, or folders with one "
            "CAD file."
        ),
    ],
    output: Annotated[
        Path,
        typer.Option("-o", "--output", help="Folder for summary.csv and one folder per model."),
    ],
    workers: Annotated[
        int | None,
        typer.Option(
            min=1, help="Models planned at once in worker processes (default: all cores)."
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="A Dask scheduler (tcp://HOST:PORT) to plan on instead of local processes "
            "(needs asgen[dask])."
        ),
    ] = None,
    seed: Seed = 0,
    runs: Runs = 10,
    generations: Generations = 100,
    population: Population = None,
    paper_rule: PaperRule = False,
    paper: Paper = False,
    precedence: Precedence = True,
    cache_dir: CacheDir = None,
    no_cache: NoCache = False,
) -> None:
    """Plan every model in MODELS_DIR; write OUT/summary.csv and OUT/<model>/plan.json.

    A model that fails gets a row with its error and the others go on; run again on the same
    OUT, the models already in summary.csv are skipped. Exits with 1 when a row has an error.
    """
    from asgen.batch import run_batch
    from asgen.relations.cache import default_cache_folder

    options = plan_options(seed, runs, generations, population, paper_rule, paper, precedence)
    planner = None
    if scheduler is not None:
        from asgen.batch_dask import dask_planner

        planner = dask_planner(scheduler, options)
    cache = None if no_cache else (cache_dir if cache_dir is not None else default_cache_folder())
    start = time.perf_counter()
    columns = (
        TextColumn("{task.description:<22}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        TextColumn("{task.fields[last]}"),
    )
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task("models", total=1, last="")

        def report(done: int, total: int, model: str) -> None:
            bar.update(task, completed=done, total=max(total, 1), last=model)

        result = run_batch(models_dir, output, options, workers, cache, report, planner)
    errors = [row for row in result.rows if row["error"]]
    out.print(
        f"{len(result.rows)} models, {result.planned} planned now, "
        f"{len(result.rows) - result.planned} done before, {len(errors)} with an error; "
        f"{time.perf_counter() - start:.1f} s"
    )
    for row in errors[:10]:
        err.print(Text.assemble((f"{row['model']}: ", "red"), row["error"]), soft_wrap=True)
    out.print(f"wrote {output / 'summary.csv'}")
    if errors:
        raise typer.Exit(1)
