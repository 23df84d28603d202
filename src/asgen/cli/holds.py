"""The printed holds of a plan: what carries each step's part, and which steps need a hold."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from asgen.relations import Relations


def support_cells(rel: Relations, order: Any, support: Any) -> list[str]:
    """Return per step what carries its part ("table", part names) or why it needs a hold."""
    if support is None or rel.support is None:
        return []
    from asgen.planning.holds import hold_reasons

    reasons = {r.step: r for r in hold_reasons(support, order, rel.support.table_parts)}
    cells = []
    for k, step in enumerate(support.steps):
        carriers = [rel.names[j] for j in step.parts] + (["table"] if step.table else [])
        reason = reasons.get(k)
        if reason is None:
            cells.append(", ".join(carriers))
        elif reason.why == "floats":
            cells.append("HOLD: floats")
        else:
            where = "tips over" if reason.why == "tips" else "in the air"
            cells.append(f"{', '.join(carriers)}; HOLD: the whole {where}")
    return cells


def describe_holds(rel: Relations, order: Any, support: Any) -> str:
    """Describe the holds of a plan, one line each: which part floats, what would carry it."""
    from asgen.planning.holds import hold_reasons
    from asgen.report.reading import listing

    table = rel.support.table_parts if rel.support is not None else ()
    reasons = hold_reasons(support, order, table)
    if not reasons:
        return "none: every part rests on what is placed before it, the whole on the table"
    lines = [f"{len(reasons)} step{'s' if len(reasons) != 1 else ''} need a hold or fixture:"]
    for r in reasons:
        part = rel.names[r.part]
        if r.why == "floats":
            what = (
                f"{listing([rel.names[j] for j in r.would])} would support it if placed before it"
                if r.would
                else "nothing it touches can carry it (it needs a fixture, or friction)"
            )
            lines.append(f"step {r.step + 1} {part} floats: {what}")
        elif r.why == "tips":
            lines.append(f"step {r.step + 1} {part}: the parts placed so far tip over")
        else:
            lines.append(
                f"step {r.step + 1} {part}: none of the parts placed so far rests on the "
                f"table (start with {listing([rel.names[j] for j in table])})"
            )
    return "\n".join(lines)
