"""``asgen check``: check sequences (a plan.json's, or a text file's) step by step."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from asgen.cli.holds import describe_holds, support_cells
from asgen.cli.options import CacheDir, ModelArgument, NoCache
from asgen.cli.output import out, progress_bar
from asgen.cli.relations import cache_setting, relations_of

if TYPE_CHECKING:
    import numpy as np

    from asgen.relations import Relations


def check(
    model: ModelArgument,
    sequence: Annotated[
        Path,
        typer.Argument(
            help="A plan.json, or a text file with one 'part direction' per line: '-z' in the "
            "assembly frame or 'model:+y' in the CAD's axes; \"quoted names\" may hold spaces "
            "or #; # starts a comment."
        ),
    ],
    paper_rule: Annotated[
        bool | None,
        typer.Option(
            "--paper-rule/--connected",
            help="Feasibility by free directions only (the paper), or also requiring every part "
            "after the first to touch a placed one. Default: the rule the plan.json was made "
            "with; --connected for a text sequence.",
        ),
    ] = None,
    cache_dir: CacheDir = None,
    no_cache: NoCache = False,
) -> None:
    """Check sequences against MODEL: per step, feasibility and blocking parts; both fitness values.

    Exits with 1 when a checked sequence is infeasible.
    """
    cache_setting.set(cache_dir, no_cache)
    from asgen.planning.io import read_plan, read_sequence, sequences_for

    with progress_bar() as progress:
        rel = relations_of(model, progress)
    connected = True if paper_rule is None else not paper_rule
    if sequence.suffix.lower() == ".json":
        plan_file = read_plan(sequence)
        orders, dirs = sequences_for(plan_file, rel)
        if paper_rule is None:
            connected = plan_file.front.options.connected
        rel = plan_file.front.options.relations_for(rel)  # the plan's precedence switch
    else:
        order, direction = read_sequence(sequence, rel)
        orders, dirs = order[None], direction[None]
    out.print(
        "rule: "
        + (
            "free directions, and every part after the first touches a placed one"
            if connected
            else "free directions only (the paper's rule)"
        )
        + f"; directions in the assembly frame (+z up = model {rel.frame.up})"
    )
    all_feasible = True
    for k in range(len(orders)):
        label = f"sequence {k + 1} of {len(orders)}" if len(orders) > 1 else "sequence"
        all_feasible &= _print_check(rel, orders[k], dirs[k], connected, label)
    if not all_feasible:
        raise typer.Exit(1)


def _print_check(
    rel: Relations, order: np.ndarray, dirs: np.ndarray, connected: bool, label: str
) -> bool:
    from asgen.directions import DIRECTIONS
    from asgen.planning.check import check_sequence
    from asgen.report.reading import model_axis_labels

    report = check_sequence(rel, order, dirs, connected)
    ev = report.evaluation
    table = Table(title=label)
    model_axis = model_axis_labels(rel)
    counted = bool(report.steps) and report.steps[0].support is not None
    columns = ["step", "part", "direction", "model axis", "feasible", "blocked by", "CSTD"]
    for column in columns + (["supported by"] if counted else []):
        table.add_column(
            column,
            justify="right" if column in ("step", "CSTD") else "left",
            no_wrap=column not in ("blocked by", "supported by"),
            min_width=max(map(len, rel.names)) if column == "part" else None,
        )
    support = _check_support(rel, report) if counted else []
    for k, step in enumerate(report.steps):
        problems = []
        if step.blocked_by:
            problems.append(", ".join(rel.names[j] for j in step.blocked_by))
        if connected and not step.connected:
            problems.append("touches no placed part")
        if step.must_follow:
            problems.append("must come after " + ", ".join(rel.names[j] for j in step.must_follow))
        table.add_row(
            str(k + 1),
            rel.names[step.part],
            "manual" if step.manual else DIRECTIONS[step.direction],
            "-" if step.manual else model_axis[step.direction],
            ("no" if problems else "yes") + (" (manual step)" if step.manual else ""),
            "; ".join(problems),
            str(step.cstd),
            *support[k : k + 1],
        )
    out.print(table)
    manual = [rel.names[step.part] for step in report.steps if step.manual]
    if manual:
        from asgen.report.reading import listing

        out.print(
            f"manual steps (a rotation, by hand; not translation-checked, not in the fitness "
            f"values): {listing(manual)}"
        )
    feasible = bool(ev.feasible[0])
    out.print(
        f"{'feasible' if feasible else 'INFEASIBLE'}: Fitness 1 (insertion) {ev.insertion[0]:g}, "
        f"Fitness 2 (constraint) {ev.constraint[0]:g}; alpha {ev.alpha[0]}, beta {ev.beta[0]}, "
        f"direction changes {ev.direction_changes[0]}, max CSTD {ev.max_cstd[0]}"
    )
    if counted:
        out.print(f"holds: {describe_holds(rel, order, _report_support(report))}")
    else:
        out.print("holds: not counted (the relations have no support data)")
    return feasible


def _report_support(report: Any) -> Any:
    """Return the ``PlanSupport`` of a checked sequence (its steps' support)."""
    return report.support


def _check_support(rel: Relations, report: Any) -> list[str]:
    """Return the "supported by" cells of a checked sequence."""
    import numpy as np

    order = np.array([step.part for step in report.steps], np.int64)
    return support_cells(rel, order, _report_support(report))
