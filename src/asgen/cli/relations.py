"""The relations a command works on, and the ``asgen relations`` command.

A relations.json is read as it is; a model is loaded and its relations computed through the
relations cache (``--cache-dir``, ``--no-cache``). ``asgen relations`` writes relations.json
and prints its summary.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from asgen.cli.options import CacheDir, ContactTolerance, ModelArgument, NoCache, Up
from asgen.cli.output import out, print_warnings, progress_bar, write_files
from asgen.errors import RelationsError
from asgen.vocabulary import Progress as ProgressCallback

if TYPE_CHECKING:
    from asgen.model import Assembly
    from asgen.relations import Relations


class _CacheSetting:
    """The relations cache the current command uses (``--cache-dir``, ``--no-cache``)."""

    def __init__(self) -> None:
        self.folder: Path | None = None
        self.enabled = True

    def set(self, folder: Path | None, no_cache: bool) -> None:
        """Use ``folder`` (None: the default folder), or no cache with ``no_cache``."""
        self.folder, self.enabled = folder, not no_cache

    def get(self) -> Any:
        """Return the ``RelationsCache`` to use, or None."""
        from asgen.relations.cache import RelationsCache, default_cache_folder

        if not self.enabled:
            return None
        return RelationsCache(self.folder if self.folder is not None else default_cache_folder())


cache_setting = _CacheSetting()


def relations_command(
    model: ModelArgument,
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Where to write relations.json.")
    ] = Path("relations.json"),
    up: Up = None,
    contact_tolerance: ContactTolerance = None,
    cache_dir: CacheDir = None,
    no_cache: NoCache = False,
) -> None:
    """Compute the part-pair relations of MODEL and write relations.json."""
    cache_setting.set(cache_dir, no_cache)
    from asgen.relations.io import relations_to_json

    start = time.perf_counter()
    with progress_bar() as progress:
        rel = relations_of(model, progress, up, contact_tolerance)
    write_files({output: relations_to_json(rel)})
    print_relations_summary(rel, time.perf_counter() - start)
    out.print(f"wrote {output}")


def print_relations_summary(rel: object, seconds: float) -> None:
    """Print the summary of a ``Relations`` value: parts, contacts, insertions, overlaps, up."""
    import numpy as np

    from asgen.directions import AXES
    from asgen.relations import Relations
    from asgen.report.reading import describe_deformation

    if not isinstance(rel, Relations):
        raise TypeError("expected Relations")
    n = rel.n
    upper = np.triu(np.ones((n, n), bool), 1)
    table = Table(title="relations", show_header=False, box=None)
    table.add_row("parts", str(n))
    table.add_row("pairs in contact", str(int((rel.contact & upper).sum())))
    model_axes = ["xyz"[int(np.argmax(np.abs(row)))] for row in rel.frame.model_to_assembly]
    insertions = [
        f"{rel.names[i]} into {rel.names[j]} along assembly {AXES[rel.insertion_axis[i, j]]} "
        f"(model {model_axes[rel.insertion_axis[i, j]]})"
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
        table.add_row(f"deformable {d.part}", describe_deformation(d, rel))
    from asgen.report.reading import reading_rows

    for label, text in reading_rows(rel):
        table.add_row(label, text)
    table.add_row(
        "tolerances",
        f"contact {rel.contact_tolerance:.3g} {rel.units}, "
        f"penetration {rel.penetration_tolerance:.3g} {rel.units}",
    )
    stages = ", ".join(f"{stage} {t:.2f}s" for stage, t in rel.timings)
    table.add_row("time", f"{seconds:.2f} s" + (f" ({stages})" if stages else ""))
    out.print(table)


def _config_text(model: Path) -> bytes | None:
    """Return the bytes of the model's asgen.toml, or None without one."""
    from asgen.model.config import find_config

    path = find_config(model)
    try:
        return None if path is None else path.read_bytes()
    except OSError:  # load_assembly has read it; gone since: key it as absent
        return None


def relations_of(
    model: Path,
    progress: ProgressCallback,
    up: str | None = None,
    contact_tolerance: float | None = None,
) -> Relations:
    """Read ``model`` as relations.json, or load the CAD model and compute its relations."""
    return model_relations(model, progress, up, contact_tolerance)[0]


def model_relations(
    model: Path,
    progress: ProgressCallback,
    up: str | None = None,
    contact_tolerance: float | None = None,
) -> tuple[Relations, Assembly | None]:
    """``relations_of`` with the assembly the relations are of (None for relations.json).

    Sub-assemblies whose parts cannot be taken apart are read as one part first
    (``asgen.relations.components``).

    Raises
    ------
    RelationsError
        A geometry option is given with a relations.json, which fixes them.
    """
    from asgen.relations.io import read_relations

    if model.suffix.lower() == ".json":
        given = {"--up": up, "--contact-tolerance": contact_tolerance}
        flags = [flag for flag, value in given.items() if value is not None]
        rel = read_relations(model)
        if flags:
            raise RelationsError(
                f"{model}: {' and '.join(flags)} cannot be used with a relations.json: its "
                f"frame (up {rel.frame.up}) and tolerances are fixed in the file; give the "
                "model instead to compute new relations"
            )
        return rel, None
    from asgen.model import load_assembly
    from asgen.relations import RelationOptions

    options = RelationOptions(up=up, contact_tolerance=contact_tolerance)
    progress("load", 0, 1)  # a bar with its clock while a large STEP file is read
    assembly = load_assembly(model)  # bad input fails before the geometry libraries load
    progress("load", 1, 1)
    from asgen.relations.cache import cached_relations

    rel, assembly, _ = cached_relations(
        assembly, options, cache_setting.get(), _config_text(model), progress
    )
    print_warnings(rel.warnings)  # the loader's warnings are among them
    return rel, assembly
