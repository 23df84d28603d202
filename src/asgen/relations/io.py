"""Read and write ``relations.json`` (``"format": "asgen.relations/1"``).

Boolean matrices are stored as one string of ``0``/``1`` per row, so that a person can read and
hand-edit them: ``free["+x"][i][j]`` is ``free[+x, i, j]``. ``C`` is a list of integer rows.
Insertions and contacts are lists of named pairs. Everything is validated on read.

Examples
--------
>>> import numpy as np
>>> from asgen.relations import Relations
>>> free = np.ones((6, 2, 2), bool)
>>> free[5, 1, 0] = free[4, 0, 1] = False
>>> rel = Relations.from_matrices(["base", "lid"], free, C=[[0, 5], [5, 0]])
>>> back = relations_from_json(relations_to_json(rel))
>>> bool((back.free == rel.free).all()), back.C.tolist()
(True, [[0, 5], [5, 0]])
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from asgen.directions import AXES, DIRECTIONS, MOTIONS
from asgen.errors import RelationsError, quoted, shortened
from asgen.files import write_text
from asgen.jsonfields import Fields, dumps_compact, join, load_json
from asgen.relations.reading import Fastener, ManualPart, UpChoice
from asgen.relations.support_io import support_from_dict, support_to_dict
from asgen.relations.values import Deformation, Frame, Relations, precedence_cycle
from asgen.vocabulary import KINDS

FORMAT = "asgen.relations/1"


def _bits(matrix: npt.NDArray[np.bool_]) -> list[str]:
    return ["".join("1" if v else "0" for v in row) for row in matrix]


def _round(value: float) -> float:
    return float(f"{value:.6g}")


def relations_to_dict(rel: Relations) -> dict[str, Any]:
    """Return the JSON-ready dictionary of ``rel``."""
    n = rel.n
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            if rel.contact[i, j]:
                centroid = rel.contact_centroid[i, j]
                pairs.append(
                    {
                        "a": rel.names[i],
                        "b": rel.names[j],
                        "C": int(rel.C[i, j]),
                        "centroid": None
                        if np.isnan(centroid).any()
                        else [_round(v) for v in centroid],
                        "overlap": _round(float(rel.overlap[i, j])),
                    }
                )
    insertions = [
        {"part": rel.names[i], "into": rel.names[j], "axis": AXES[int(rel.insertion_axis[i, j])]}
        for i, j in np.argwhere(rel.insertion)
    ]
    return {
        "format": FORMAT,
        "units": rel.units,
        "parts": [
            {"name": name, "kind": kind} for name, kind in zip(rel.names, rel.kinds, strict=True)
        ],
        "frame": {
            "up": rel.frame.up,
            "model_to_assembly": rel.frame.model_to_assembly.tolist(),
            "direction_vectors_model": {
                label: vector.tolist()
                for label, vector in zip(DIRECTIONS, rel.frame.vectors_in_model(), strict=True)
            },
            "choice": None if rel.up_choice is None else _choice_dict(rel.up_choice),
        },
        "tolerances": {
            "contact": _round(rel.contact_tolerance),
            "penetration": _round(rel.penetration_tolerance),
            "clearance": _round(rel.clearance_limit),
        },
        "free": {label: _bits(rel.free[d]) for d, label in enumerate(DIRECTIONS)},
        "contact": _bits(rel.contact),
        "cfree": {label: _bits(rel.cfree[m]) for m, label in enumerate(MOTIONS)},
        "C": rel.C.tolist(),
        "insertions": insertions,
        "contacts": pairs,
        "deformations": [
            {
                "part": d.part,
                "kind": d.kind,
                "kind_source": d.kind_source,
                "factor": None if d.factor is None else _round(d.factor),
                "freed": list(d.freed),
                "end_pieces": list(d.end_pieces),
                "note": d.note,
            }
            for d in rel.deformations
        ],
        "precedence": [
            {"before": rel.names[a], "after": rel.names[b], "why": rel.why(int(a), int(b))}
            for a, b in np.argwhere(rel.precedence)
        ],
        "fasteners": [
            {
                "part": f.part,
                "role": f.role,
                "why": list(f.why),
                "axis": f.axis,
                "threads": list(f.threads),
            }
            for f in rel.fasteners
        ],
        "manual": [
            {"part": m.part, "why": m.why, "hooks": list(m.hooks), "rotations": list(m.rotations)}
            for m in rel.manual
        ],
        **({} if rel.support is None else {"support": support_to_dict(rel.support, rel.names)}),
        "warnings": list(rel.warnings),
        "timings": {stage: round(seconds, 4) for stage, seconds in rel.timings},
    }


def _choice_dict(choice: UpChoice) -> dict[str, Any]:
    runner = choice.runner_up
    return {
        "rule": choice.rule,
        "native": choice.native,
        "poses": [{"up": up, "area": _round(area)} for up, area in choice.poses],
        "runner_up": None if runner is None else runner[0],
        "ignored_small_parts": choice.ignored,
    }


def relations_to_json(rel: Relations) -> str:
    """Serialise ``rel`` as the text of a ``relations.json`` file (strict JSON: no NaN).

    Indented by one space, each list of numbers (a coordinate, a row of ``C``) on one line.
    """
    return dumps_compact(relations_to_dict(rel), RelationsError, "relations.json") + "\n"


def write_relations(rel: Relations, path: str | Path) -> Path:
    """Write ``rel`` to ``path`` as ``relations.json`` at once (``asgen.files.write_text``).

    Returns the path written.
    """
    out = Path(path)
    write_text(out, relations_to_json(rel))
    return out


def read_relations(path: str | Path) -> Relations:
    """Read and validate a ``relations.json`` file.

    Raises
    ------
    RelationsError
        Naming the file, the field and what is wrong with it.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise RelationsError(f"{path}: cannot read ({error.strerror or error})") from None
    return relations_from_json(data, str(path))


def relations_from_json(text: str | bytes, source: str = "relations.json") -> Relations:
    """Parse the text of a ``relations.json`` file into ``Relations`` (``source`` names it)."""
    return relations_from_dict(load_json(text, RelationsError, source), source)


def _read_bits(fields: Fields, data: Any, key: str, where: str, n: int) -> npt.NDArray[np.bool_]:
    """Read a boolean matrix stored as ``n`` strings of ``n`` characters ``0``/``1``."""
    rows = fields.get(data, key, where, list)
    path = join(where, key)
    if len(rows) != n:
        raise fields.fail(path, f"expected {n} rows (one per part), got {len(rows)}")
    for i, row in enumerate(rows):  # strip leaves nothing of a string of 0s and 1s
        if not isinstance(row, str) or len(row) != n or row.strip("01"):
            fields.string(rows, i, path)
            raise fields.fail(join(path, i), f"expected a string of {n} characters 0 or 1")
    text = "".join(rows).encode("ascii")
    return (np.frombuffer(text, np.uint8) == ord("1")).reshape(n, n)


def _read_counts(fields: Fields, data: Any, key: str, n: int) -> npt.NDArray[np.int64]:
    """Read ``n`` rows of ``n`` integers in ``0..12`` (the matrix C)."""
    rows = fields.get(data, key, "", list)
    if len(rows) != n:
        raise fields.fail(key, f"expected {n} rows (one per part), got {len(rows)}")
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != n:
            fields.get(rows, i, key, list)
            raise fields.fail(f"{key}[{i}]", f"expected {n} integers, got {len(row)}")
        if not all(type(v) is int and 0 <= v <= 12 for v in row):
            for j in range(n):  # the first bad entry, for the message
                fields.integer(row, j, f"{key}[{i}]", 0, 12)
    return np.array(rows, np.int64).reshape(n, n)


def _names(fields: Fields, data: Any, key: str, where: str) -> tuple[str, ...]:
    """Read a list of strings."""
    items = fields.get(data, key, where, list, [])
    return tuple(fields.string(items, k, join(where, key)) for k in range(len(items)))


def relations_from_dict(data: Any, source: str = "relations.json") -> Relations:
    """Build ``Relations`` from the dictionary of a ``relations.json`` file, validating it.

    Raises
    ------
    RelationsError
        ``SOURCE: FIELD: what is wrong``, for the first field that is missing, of the wrong
        type or out of range, or for an identity of the relations that does not hold.
    """
    r = Fields(RelationsError, source)
    fmt = r.string(data, "format", "")
    if fmt != FORMAT:
        raise r.fail("format", f"expected {FORMAT!r}, got {quoted(fmt)}")
    parts = r.get(data, "parts", "", list)
    names, kinds = [], []
    for k, part in enumerate(parts):
        names.append(r.string(part, "name", f"parts[{k}]"))
        kinds.append(r.string(part, "kind", f"parts[{k}]"))
        if kinds[-1] not in KINDS:
            raise r.fail(
                f"parts[{k}].kind", f"{quoted(kinds[-1])} is not one of {', '.join(KINDS)}"
            )
    n = len(names)
    if n == 0:
        raise r.fail("parts", "no parts")
    if len(set(names)) != n:
        twice = sorted({name for name in names if names.count(name) > 1})
        raise r.fail("parts", f"names given twice: {', '.join(map(shortened, twice))}")
    index = {name: k for k, name in enumerate(names)}

    def part_index(item: Any, key: str, where: str) -> int:
        name = r.string(item, key, where)
        if name not in index:
            raise r.fail(join(where, key), f"names unknown part {quoted(name)}")
        return index[name]

    frame_data = r.get(data, "frame", "", dict)
    up = r.string(frame_data, "up", "frame")
    try:
        frame = Frame(up)
    except RelationsError as exc:
        raise r.fail("frame.up", str(exc)) from None
    rotation = r.get(frame_data, "model_to_assembly", "frame", list, None)
    if rotation is not None and rotation != frame.model_to_assembly.tolist():
        raise r.fail(
            "frame.model_to_assembly",
            f"{shortened(repr(rotation))} does not belong to up {frame.up!r} "
            f"(expected {frame.model_to_assembly.tolist()})",
        )
    free_data = r.get(data, "free", "", dict)
    free = np.array([_read_bits(r, free_data, label, "free", n) for label in DIRECTIONS])
    cfree_data = r.get(data, "cfree", "", dict)
    cfree = np.array([_read_bits(r, cfree_data, label, "cfree", n) for label in MOTIONS])
    contact = _read_bits(r, data, "contact", "", n)
    C = _read_counts(r, data, "C", n)
    insertion = np.zeros((n, n), bool)
    axis = np.full((n, n), -1, np.int64)
    for k, item in enumerate(r.get(data, "insertions", "", list)):
        where = f"insertions[{k}]"
        i = part_index(item, "part", where)
        j = part_index(item, "into", where)
        label = r.string(item, "axis", where)
        if label not in AXES:
            raise r.fail(f"{where}.axis", f"{quoted(label)} is not x, y or z")
        insertion[i, j] = True
        axis[i, j] = AXES.index(label)
    centroid = np.full((n, n, 3), np.nan)
    overlap = np.zeros((n, n))
    for k, item in enumerate(r.get(data, "contacts", "", list, [])):
        where = f"contacts[{k}]"
        i = part_index(item, "a", where)
        j = part_index(item, "b", where)
        if not contact[i, j]:
            raise r.fail(
                where,
                f"lists {quoted(names[i])} and {quoted(names[j])}, which the contact matrix "
                "says do not touch",
            )
        c = r.integer(item, "C", where, 0, 12, int(C[i, j]))
        if c != C[i, j]:
            raise r.fail(f"{where}.C", f"is {c}, the C matrix says {C[i, j]}")
        if r.get(item, "centroid", where, (list, type(None)), None) is not None:
            centroid[i, j] = centroid[j, i] = r.numbers(item, "centroid", where, 3)
        depth = r.number(item, "overlap", where, 0.0, default=0.0)
        overlap[i, j] = overlap[j, i] = depth
    tolerances = r.get(data, "tolerances", "", dict, {})
    lengths = {
        key: r.number(tolerances, key, "tolerances", 0.0, default=0.0)
        for key in ("contact", "penetration", "clearance")
    }
    deformations = []
    for k, d in enumerate(r.get(data, "deformations", "", list, [])):
        where = f"deformations[{k}]"
        factor = r.get(d, "factor", where, (float, type(None)), None)
        if factor is not None:
            factor = r.number(d, "factor", where, 0.0)
            if factor == 0.0:
                raise r.fail(f"{where}.factor", "must be a positive number or null, got 0")
        part = part_index(d, "part", where)
        kind = r.string(d, "kind", where)
        if kind != kinds[part] or kind == "rigid":
            raise r.fail(
                f"{where}.kind",
                f"{quoted(kind)}, but part {quoted(names[part])} is {kinds[part]!r}"
                + (" (rigid parts have no deformation)" if kinds[part] == "rigid" else ""),
            )
        deformations.append(
            Deformation(
                part=names[part],
                kind=kind,
                kind_source=r.string(d, "kind_source", where, "file"),
                factor=factor,
                freed=_names(r, d, "freed", where),
                end_pieces=_names(r, d, "end_pieces", where),
                note=r.string(d, "note", where, ""),
            )
        )
    precedence = np.zeros((n, n), bool)
    reasons = []
    entry: dict[tuple[int, int], int] = {}
    for k, item in enumerate(r.get(data, "precedence", "", list, [])):
        where = f"precedence[{k}]"
        a = part_index(item, "before", where)
        b = part_index(item, "after", where)
        why = r.string(item, "why", where, "given")
        if a == b:
            raise r.fail(where, f"part {quoted(names[a])} cannot come before itself")
        if (a, b) in entry:
            raise r.fail(where, f"repeats precedence[{entry[a, b]}]")
        entry[a, b] = k
        precedence[a, b] = True
        reasons.append((names[a], names[b], why))
    cycle = precedence_cycle(precedence)
    if cycle is not None:
        links = [(cycle[i], cycle[(i + 1) % len(cycle)]) for i in range(len(cycle))]
        raise r.fail(
            "precedence",
            "entries form a cycle: "
            + ", ".join(
                f"precedence[{entry[a, b]}] ({shortened(names[a])} before {shortened(names[b])})"
                for a, b in links
            ),
        )
    fasteners = []
    for k, item in enumerate(r.get(data, "fasteners", "", list, [])):
        where = f"fasteners[{k}]"
        axis_label = r.get(item, "axis", where, (str, type(None)), None)
        if axis_label is not None and axis_label not in AXES:
            raise r.fail(f"{where}.axis", f"{quoted(axis_label)} is not x, y, z or null")
        fasteners.append(
            Fastener(
                part=r.string(item, "part", where),
                role=r.string(item, "role", where),
                why=_names(r, item, "why", where),
                axis=axis_label,
                threads=_names(r, item, "threads", where),
            )
        )
    manual = []
    for k, item in enumerate(r.get(data, "manual", "", list, [])):
        where = f"manual[{k}]"
        manual.append(
            ManualPart(
                part=r.string(item, "part", where),
                why=r.string(item, "why", where),
                hooks=_names(r, item, "hooks", where),
                rotations=_names(r, item, "rotations", where),
            )
        )
    choice = _read_choice(r, r.get(frame_data, "choice", "frame", (dict, type(None)), None), up)
    timings_data = r.get(data, "timings", "", dict, {})
    timings = tuple(
        (stage, r.number(timings_data, stage, "timings", 0.0)) for stage in timings_data
    )
    support = None
    if r.get(data, "support", "", (dict, type(None)), None) is not None:
        try:
            support = support_from_dict(r, data["support"], names)
        except RelationsError as exc:
            if str(exc).startswith(f"{source}: "):
                raise
            raise r.fail("support", str(exc).removeprefix("support: ")) from None
    try:
        return Relations(
            names=tuple(names),
            kinds=tuple(kinds),
            frame=frame,
            free=free,
            contact=contact,
            cfree=cfree,
            C=C,
            insertion=insertion,
            insertion_axis=axis,
            contact_centroid=centroid,
            overlap=overlap,
            contact_tolerance=lengths["contact"],
            penetration_tolerance=lengths["penetration"],
            clearance_limit=lengths["clearance"],
            units=r.string(data, "units", "", "mm"),
            deformations=tuple(deformations),
            warnings=_names(r, data, "warnings", ""),
            timings=timings,
            precedence=precedence,
            precedence_why=tuple(reasons),
            fasteners=tuple(fasteners),
            manual=tuple(manual),
            up_choice=choice,
            support=support,
        )
    except RelationsError as exc:  # an identity of the relations fails
        raise r.fail(_field_of(str(exc)), str(exc)) from None


def _field_of(message: str) -> str:
    """Return the field of ``relations.json`` that a ``validate_relations`` message is about."""
    word = message.replace("[", " ").split(None, 1)[0] if message.strip() else ""
    if word in ("insertion", "insertion_axis", "ring-shaped"):
        return "insertions"
    known = ("free", "contact", "cfree", "C", "precedence", "fasteners", "manual", "support")
    return word if word in known else "relations"


def _read_choice(r: Fields, data: dict[str, Any] | None, up: str) -> UpChoice | None:
    """``frame.choice`` of a relations.json (optional): how the up axis was chosen."""
    if data is None:
        return None
    where = "frame.choice"
    rule = r.string(data, "rule", where)
    if rule not in ("widest", "native"):
        raise r.fail(f"{where}.rule", f"{quoted(rule)}, expected 'widest' or 'native'")
    poses = []
    pose_list = r.get(data, "poses", where, list)
    for k in range(len(pose_list)):
        at = f"{where}.poses[{k}]"
        pose = r.get(pose_list, k, f"{where}.poses", dict)
        label = r.string(pose, "up", at)
        if label not in DIRECTIONS:
            raise r.fail(f"{at}.up", f"{quoted(label)} is not a model axis")
        poses.append((label, r.number(pose, "area", at, 0.0)))
    native = r.get(data, "native", where, (str, type(None)), None)
    if native is not None and native not in DIRECTIONS:
        raise r.fail(f"{where}.native", f"{quoted(native)} is not a model axis")
    ignored = r.integer(data, "ignored_small_parts", where, 0, default=0)
    return UpChoice(up=up, rule=rule, poses=tuple(poses), native=native, ignored=ignored)
