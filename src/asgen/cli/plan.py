"""``asgen plan`` and ``asgen demo``: plan a model, write its files, print the summary.

The files: plan.json, relations.json and the report (``asgen.report.stage``); the summary is
the front's tables (``asgen.cli.front``) or, with ``--json``, one JSON object.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from asgen.cli.front import print_front
from asgen.cli.options import (
    CacheDir,
    ContactTolerance,
    Generations,
    Jobs,
    Json,
    ModelArgument,
    NoCache,
    NoReport,
    Paper,
    PaperRule,
    Population,
    Precedence,
    Quiet,
    Runs,
    Seed,
    Up,
    plan_options,
)
from asgen.cli.output import out, print_json, progress_bar, terminal, warn, write_files
from asgen.cli.relations import cache_setting, model_relations
from asgen.errors import InfeasibleError
from asgen.files import model_path_for
from asgen.runtime import StageClock, check_memory
from asgen.vocabulary import Progress as ProgressCallback

if TYPE_CHECKING:
    from asgen.model import Assembly
    from asgen.planning.values import Front, PlanOptions
    from asgen.relations import Relations


DEMO_MODEL = "wrs2020_belt_drive"


def _jobs(jobs: int | None, n: int, options: PlanOptions) -> int:
    """Return ``jobs``; when None, all cores if the GA is long enough to gain from them."""
    from asgen.planning.runs import auto_jobs

    return auto_jobs(n, options) if jobs is None else jobs


def _plan_and_write(
    model: Path,
    output: Path,
    options: PlanOptions,
    up: str | None = None,
    contact_tolerance: float | None = None,
    report: bool = True,
    as_json: bool = False,
    jobs: int | None = None,
) -> Path | None:
    """Plan ``model``; write plan.json, relations.json and the report into ``output``.

    Returns the path of report.html, or None where no report was made.
    """
    from asgen.planning.io import dumps_plan
    from asgen.planning.plan import plan
    from asgen.relations.io import relations_to_json

    clock = StageClock()
    with progress_bar() as progress:
        rel, assembly = model_relations(model, progress, up, contact_tolerance)
        clock.mark("relations")
        check_memory(
            options.memory_for(rel.n),
            f"planning {rel.n} parts with population {options.population_for(rel.n):,} and "
            f"{options.samples_for(rel.n):,} initial samples",
            "give a smaller --population",
        )
        try:
            front = plan(rel, options, progress=progress, jobs=_jobs(jobs, rel.n, options))
        except InfeasibleError as error:
            raise _with_settings(error, rel, assembly) from None
        clock.mark("planning")
        files: dict[Path, str | bytes] = {
            output / "relations.json": relations_to_json(rel),
            output / "plan.json": dumps_plan(front, rel, model_path_for(model, output)),
        }
        made, notes = _report_stage(report, assembly, rel, front, clock, progress)
        files.update({output / name: data for name, data in made.items()})
    write_files(files)
    clock.mark("writing")
    for note in notes:  # after the files: an error is the only line when writing fails
        warn(note)
    if as_json:
        print_json(_summary_dict(model, output, rel, front, clock, sorted(p.name for p in files)))
        return output / "report.html" if made else None
    print_front(rel, front, clock)
    out.print(
        f"wrote {output / 'plan.json'} and {output / 'relations.json'}"
        + (f" and {len(made)} report files" if made else "")
    )
    return output / "report.html" if made else None


def _report_stage(
    report: bool,
    assembly: Assembly | None,
    rel: Relations,
    front: Front,
    clock: StageClock,
    progress: ProgressCallback,
) -> tuple[dict[str, bytes], tuple[str, ...]]:
    """Make the report files (``asgen.report.stage.plan_report``) and the notes to print.

    ``({}, ())`` with ``--no-report``. A relations.json holds no meshes: no files, and a note
    says so. The report's own notes (no Chromium: no storyboard) are each one warning line.
    """
    if not report:
        return {}, ()
    if assembly is None:
        return {}, (
            "no report: a relations.json holds no meshes; give the model itself for "
            "report.html, viewer.html and sequence.glb (or --no-report)",
        )
    from asgen.report.stage import plan_report

    made = plan_report(assembly, rel, front, timings=clock.stages, progress=progress)
    clock.mark("report")
    return made.files, made.notes


def _summary_dict(
    model: Path,
    output: Path,
    rel: Relations,
    front: Front,
    clock: StageClock,
    files: list[str],
) -> dict[str, Any]:
    """Return the summary of ``asgen plan`` as plain JSON data (``--json``)."""
    from asgen.directions import DIRECTIONS

    best = front.best_plan
    hood = front.neighbourhood
    fitness = {"insertion": best.insertion, "constraint": best.constraint}
    if best.holds is not None:
        fitness["holds"] = best.holds
    return {
        "model": str(model),
        "output": str(output),
        "parts": rel.n,
        "up": rel.frame.up,
        "mode": front.options.mode,
        "seed": front.options.seed,
        "best": {
            "steps": [
                {
                    "part": rel.names[part],
                    "direction": None if direction < 0 else DIRECTIONS[direction],
                    "cstd": int(cstd),
                }
                for part, direction, cstd in zip(best.order, best.dirs, best.cstd, strict=True)
            ],
            "fitness": fitness,
            "alpha": best.alpha,
            "beta": best.beta,
            "direction_changes": best.direction_changes,
            "max_cstd": best.max_cstd,
        },
        "front": len(front.plans),
        "hypervolume_ratio": front.hypervolume_ratio,
        "neighbourhood": None
        if hood is None
        else {
            "moves": hood.n_moves,
            "feasible": hood.n_feasible,
            "dominating": hood.n_dominating,
        },
        "warnings": list(rel.warnings),
        "notes": list(front.notes),
        "files": files,
        "report": "report.html" in files,
        "time": {
            "total": clock.total,
            "stages": dict(clock.stages),
            "planning": {stage: t for stage, t in front.timings if stage != "total"},
        },
    }


def plan_command(
    model: ModelArgument,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Folder for plan.json and relations.json.")
    ] = Path("asgen-plan"),
    seed: Seed = 0,
    runs: Runs = 10,
    generations: Generations = 100,
    population: Population = None,
    paper_rule: PaperRule = False,
    paper: Paper = False,
    precedence: Precedence = True,
    up: Up = None,
    contact_tolerance: ContactTolerance = None,
    no_report: NoReport = False,
    quiet: Quiet = False,
    as_json: Json = False,
    jobs: Jobs = None,
    cache_dir: CacheDir = None,
    no_cache: NoCache = False,
) -> None:
    """Plan Pareto-optimal assembly sequences of MODEL; write OUT/plan.json, relations.json, report.

    The report: report.html, viewer.html, sequence.glb, the plots (PNG and SVG) and the
    storyboard (headless Chromium; left out, with a warning, where none is installed).
    """
    cache_setting.set(cache_dir, no_cache)
    options = plan_options(seed, runs, generations, population, paper_rule, paper, precedence)
    with terminal(quiet, as_json):
        _plan_and_write(model, output, options, up, contact_tolerance, not no_report, as_json, jobs)


def demo(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")] = Path(
        "asgen-demo"
    ),
    seed: Seed = 0,
    no_report: NoReport = False,
    quiet: Quiet = False,
    as_json: Json = False,
) -> None:
    """Plan the bundled WRS 2020 belt-drive unit (16 parts, a rubber belt); write ./asgen-demo/.

    Ends by printing where report.html is.
    """
    from importlib.resources import as_file, files

    resource = files("asgen") / "data" / DEMO_MODEL
    with as_file(resource) as model, terminal(quiet, as_json):
        out.print(f"planning the bundled model {DEMO_MODEL} (World Robot Summit 2020, MIT licence)")
        page = _plan_and_write(
            Path(model),
            output,
            plan_options(seed, 10, 100, None),
            report=not no_report,
            as_json=as_json,
        )
        if page is not None:
            out.print(f"the report: {page} (open it in a browser; viewer.html is the 3D viewer)")


def _with_settings(error: InfeasibleError, rel: Relations, assembly: Assembly | None) -> Exception:
    """Return the error with the asgen.toml lines that resolve its obstacles added."""
    from asgen.planning.obstacles import obstacle_settings

    if not error.obstacles:
        return error
    paths = {p.name: p.path for p in assembly.parts} if assembly is not None else None
    split = assembly.split if assembly is not None else ()
    settings = obstacle_settings(rel, error.obstacles, paths, split)
    where = "asgen.toml beside the model" if assembly is not None else "asgen.toml"
    return InfeasibleError(
        f"{error}\n{where} that would let the rest plan:\n{settings}",
        parts=error.parts,
        obstacles=error.obstacles,
    )
