"""The printed summary of a plan's front (``asgen plan``, ``asgen demo``).

The best plan's steps (direction, model axis, CSTD, what carries each part), then one line
each on its fitness and holds, the mode, the front, the runs, the exact comparison, the
neighbourhood and the time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.table import Table

from asgen.cli.holds import describe_holds, support_cells
from asgen.cli.output import out
from asgen.runtime import StageClock

if TYPE_CHECKING:
    import numpy as np

    from asgen.planning.values import Front, PlanOptions
    from asgen.relations import Relations


def print_front(rel: Relations, front: Front, clock: StageClock) -> None:
    """Print the best plan of ``front`` as a table, then the summary of the run."""
    from asgen.directions import DIRECTIONS
    from asgen.report.reading import describe_deformation, model_axis_labels

    best = front.best_plan
    title = (
        "best plan ("
        + ("fewest holds, then " if "holds" in front.objectives else "")
        + "highest Fitness 1 + Fitness 2)"
    )
    table = Table(title=title)
    table.add_column("step", justify="right")
    table.add_column("part", no_wrap=True, min_width=max(map(len, rel.names)))
    table.add_column("direction")
    table.add_column("model axis")
    table.add_column("CSTD", justify="right")
    support = support_cells(rel, best.order, best.support)
    if support:
        table.add_column("supported by")
    model_axis = model_axis_labels(rel)
    for k, (part, direction) in enumerate(zip(best.order, best.dirs, strict=True)):
        manual = direction < 0
        table.add_row(
            str(k + 1),
            rel.names[part],
            "manual" if manual else DIRECTIONS[direction],
            "-" if manual else model_axis[direction],
            str(best.cstd[k]) + (" (not in H)" if manual else ""),
            *support[k : k + 1],
        )
    out.print(table)
    out.print(
        f"directions are in the assembly frame (+z up = model {rel.frame.up}); "
        "-z means the part comes down from above"
    )
    population = front.options.population_for(front.n)
    final_feasible = sum(int(h.feasible[-1]) for h in front.history)
    final_total = population * len(front.history)
    summary = Table(show_header=False, box=None)
    summary.add_row(
        "best plan",
        f"Fitness 1 (insertion) {best.insertion:g}, Fitness 2 (constraint) {best.constraint:g}"
        + ("" if best.holds is None else f", holds {best.holds}")
        + f"; alpha {best.alpha}, beta {best.beta}, direction changes "
        f"{best.direction_changes}, max CSTD {best.max_cstd}",
    )
    if best.support is not None:
        label = "holds" if best.holds is not None else "holds (not an objective)"
        text = describe_holds(rel, best.order, best.support)
        exact = front.exact
        if exact is not None and exact.points.shape[1] == 3 and len(exact.points):
            fewest = int(-exact.points[:, 2].max())
            text += f"\nthe fewest holds any feasible sequence needs: {fewest} (exact front)"
        summary.add_row(label, text)
    for note in front.notes:
        summary.add_row("note", note)
    summary.add_row("mode", _describe_mode(front.options))
    summary.add_row("front", _describe_front(front))
    if front.seeded:
        summary.add_row(
            "start",
            f"{front.seeded} start chromosome{'s' if front.seeded != 1 else ''} over the runs "
            "copied from the feasibility search's witness sequence (reverse disassembly "
            "dead-ended under the connected rule)",
        )
    for d in rel.deformations:
        summary.add_row(f"deformable {d.part}", describe_deformation(d, rel))
    from asgen.report.reading import listing, reading_rows

    for label, text in reading_rows(rel):
        summary.add_row(label, text)
    if rel.fasteners:
        from asgen.planning.fastening import fasteners_last

        order = fasteners_last(rel, best.order)
        summary.add_row(
            "fasteners last",
            f"{order.last} of {order.fasteners} fasteners come after every part they join in "
            "the best plan" + (f"; not: {listing(order.late)}" if order.late else ""),
        )
    if final_total:
        summary.add_row(
            "feasible plans",
            f"{final_feasible}/{final_total} of the final populations "
            f"({100 * final_feasible / final_total:.0f}%)",
        )
    summary.add_row("runs' best", _describe_runs(front))
    ratio = front.hypervolume_ratio
    summary.add_row(
        "hypervolume GA/exact",
        "not computed (model above the exact bound)" if ratio is None else f"{100 * ratio:.1f}%",
    )
    hood = front.neighbourhood
    if hood is not None:
        beaten = hood.n_dominating
        summary.add_row(
            "neighbourhood",
            f"{hood.n_feasible}/{hood.n_moves} single-part moves of the best plan feasible "
            f"({100 * hood.n_feasible / max(hood.n_moves, 1):.1f}%); "
            + (
                "none dominates it"
                if beaten == 0
                else f"{beaten} dominate{'s' if beaten == 1 else ''} it"
            ),
        )
    summary.add_row("time", clock.describe({"planning": front.timings}))
    out.print(summary)


def _describe_mode(options: PlanOptions) -> str:
    """Return one line on which GA ran: asgen's, the paper's, or a mix of switches."""
    from asgen.planning.options import EXTENSION_SWITCHES

    if options.mode == "paper":
        text = "paper: the paper's GA, every asgen extension off"
    elif options.mode == "asgen":
        text = "asgen: connected rule, best directions, wide start, repair, local search, holds"
    else:
        on = [name for name in EXTENSION_SWITCHES if getattr(options, name)]
        text = "custom: on " + (", ".join(on) if on else "none of the extensions")
    return text + ("" if options.precedence else "; ring precedence off")


def _describe_front(front: Front) -> str:
    """Return one line on the front: its size and where its plans came from."""
    count = len(front.plans)
    text = f"{count} Pareto-optimal plan{'s' if count != 1 else ''}, all feasible"
    sources = [p.source for p in front.plans]
    if all(source == "witness" for source in sources):
        return text + (
            "; the GA found nothing better than the feasibility search's witness sequence, "
            "which is all the front holds"
        )
    found = sources.count("local")
    exact = sources.count("exact")
    parts = []
    if found:
        parts.append(f"{found} found by the local search")
    if exact:
        parts.append(f"{exact} from the exact front")
    if "witness" in sources:
        parts.append("1 is the feasibility search's witness sequence")
    return text + (f" ({'; '.join(parts)})" if parts else "")


def _describe_runs(front: Front) -> str:
    """Return the reproducibility line: each run's best, mean +- 2 sd over the runs."""
    import numpy as np

    bests = [h.best for h in front.history if h.best]
    runs = len(front.history)
    if not bests:
        return f"no run ended with a feasible chromosome ({runs} runs)"
    values = np.array(bests, dtype=float)  # (runs, objectives)

    def spread(column: np.ndarray) -> str:
        return f"{column.mean():.4g} +- {2 * column.std():.3g}"

    parts = [f"Fitness {k + 1} {spread(values[:, k])}" for k in range(2)]
    parts.append(f"sum {spread(values[:, :2].sum(axis=1))}")
    if values.shape[1] > 2:
        parts.append(f"holds {spread(values[:, 2])}")
    return ", ".join(parts) + f" (mean +- 2 sd over {len(bests)} of {runs} runs)"
