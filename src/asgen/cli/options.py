"""The arguments and options several commands share, and the ``PlanOptions`` they make."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from asgen.planning.values import PlanOptions


Up = Annotated[
    str | None,
    typer.Option(
        help="The model axis that points up (+x..-z); found from the shape when not given."
    ),
]
ContactTolerance = Annotated[
    float | None, typer.Option(help="Contact distance in model units (default: from the size).")
]


CacheDir = Annotated[
    Path | None,
    typer.Option(
        "--cache-dir",
        envvar="ASGEN_CACHE_DIR",
        help="Folder of the relations cache (default: ~/.cache/asgen/relations).",
        show_default=False,
    ),
]
NoCache = Annotated[
    bool,
    typer.Option("--no-cache", help="Compute the relations afresh; neither read nor store them."),
]


ModelArgument = Annotated[
    Path, typer.Argument(help="A folder of part meshes, one CAD file, or a relations.json.")
]
Seed = Annotated[
    int, typer.Option(help="Seed of the first run; the same seed gives the same plan.")
]
Runs = Annotated[int, typer.Option(help="Independent GA runs (the paper: 10).")]
Generations = Annotated[int, typer.Option(help="Generations per run (the paper: 100).")]
Population = Annotated[
    int | None, typer.Option(help="Chromosomes per generation (default: the number of parts).")
]
PaperRule = Annotated[
    bool,
    typer.Option(
        "--paper-rule",
        help="Feasibility by free directions only (the paper); by default every part after the "
        "first must also touch a part placed before it.",
    ),
]
Paper = Annotated[
    bool,
    typer.Option(
        "--paper",
        help="The paper's GA exactly: every asgen extension off (connected rule, best "
        "directions, wide start, repair, local search, exact merge, survival tie-breaks).",
    ),
]
NoReport = Annotated[
    bool,
    typer.Option(
        "--no-report",
        help="Write plan.json and relations.json only: no report.html, viewer.html, "
        "sequence.glb, plots or storyboard.",
    ),
]
Quiet = Annotated[
    bool,
    typer.Option("--quiet", "-q", help="Print nothing but errors: no progress, tables, warnings."),
]
Json = Annotated[
    bool,
    typer.Option(
        "--json", help="Print the summary as one JSON object on stdout (and nothing else there)."
    ),
]
Precedence = Annotated[
    bool,
    typer.Option(
        "--precedence/--no-precedence",
        help="Assemble a ring (belt, band) after the parts it wraps (asgen's addition; on "
        "also with --paper).",
    ),
]


Jobs = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        "-j",
        min=1,
        help="Processes for the GA's runs (default: all cores when the GA takes more than a few "
        "seconds); the plan is the same for any number.",
    ),
]


def plan_options(
    seed: int,
    runs: int,
    generations: int,
    population: int | None,
    paper_rule: bool = False,
    paper: bool = False,
    precedence: bool = True,
) -> PlanOptions:
    """Return the ``PlanOptions`` of the GA flags (``--paper`` starts from the paper's)."""
    from asgen.planning.values import PlanOptions

    common: dict[str, Any] = {
        "seed": seed,
        "runs": runs,
        "generations": generations,
        "population": population,
        "precedence": precedence,
    }
    if paper:
        return PlanOptions.paper(**common)
    return PlanOptions(connected=not paper_rule, **common)
