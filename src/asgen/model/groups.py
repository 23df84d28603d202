"""Sub-assemblies of the model's tree, and parts read as one (``asgen.toml`` ``merge``).

A sub-assembly is a name in some ``Part.path``; its members are the parts whose path holds
it. ``sub_assemblies`` lists them innermost first; ``merge_parts`` builds the one part that
stands for several (its mesh holds every member's triangles, vertices kept apart per member,
so each member stays a closed shell of its own); ``apply_config`` does what ``asgen.toml``
asks: ``merge`` (list: sub-assemblies; table: named groups of parts), ``split``, and
``[parts.NAME]`` naming a sub-assembly (read as one part with those settings).
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable, Sequence

import numpy as np
import trimesh

from asgen.errors import ModelError
from asgen.model.assembly import Part
from asgen.model.names import natural_key, unique_names
from asgen.model.settings import ModelConfig


def sub_assemblies(parts: Sequence[Part]) -> list[tuple[str, tuple[int, ...]]]:
    """Return each sub-assembly's name and member indices, innermost (deepest) first.

    Examples
    --------
    >>> import trimesh
    >>> box = trimesh.creation.box()
    >>> parts = [Part("a", box, path=("top", "servo")), Part("b", box, path=("top", "servo")),
    ...          Part("c", box, path=("top",))]
    >>> sub_assemblies(parts)
    [('servo', (0, 1)), ('top', (0, 1, 2))]
    """
    depth: dict[str, int] = {}
    members: dict[str, list[int]] = {}
    for k, part in enumerate(parts):
        for level, name in enumerate(part.path):
            depth.setdefault(name, level)
            members.setdefault(name, []).append(k)
    order = sorted(members, key=lambda name: (-depth[name], members[name][0]))
    return [(name, tuple(members[name])) for name in order]


def merge_parts(
    members: Sequence[Part],
    name: str,
    path: tuple[str, ...],
    kind: str = "rigid",
    kind_source: str = "default",
    end_pieces: tuple[str, ...] = (),
) -> Part:
    """One part made of ``members``: their triangles together, named ``name``.

    ``Part.members`` lists the original parts (the members of merged members, flattened).

    Examples
    --------
    >>> import trimesh
    >>> a, b = trimesh.creation.box(), trimesh.creation.box()
    >>> _ = b.apply_translation([1, 0, 0])
    >>> servo = merge_parts([Part("case", a), Part("horn", b)], "servo", ())
    >>> servo.members, len(servo.mesh.faces), float(servo.mesh.volume)
    (('case', 'horn'), 24, 2.0)
    """
    vertices = [p.mesh.vertices for p in members]
    offsets = np.cumsum([0] + [len(v) for v in vertices[:-1]])
    mesh = trimesh.Trimesh(
        vertices=np.concatenate(vertices),
        faces=np.concatenate([p.mesh.faces + o for p, o in zip(members, offsets, strict=True)]),
        process=False,
    )
    leaves = tuple(leaf for p in members for leaf in (p.members or (p.name,)))
    return Part(
        name=name,
        mesh=mesh,
        kind=kind,  # type: ignore[arg-type]  # validated by Part
        kind_source=kind_source,  # type: ignore[arg-type]
        source=members[0].source,
        end_pieces=end_pieces,
        path=path,
        members=leaves,
    )


MakePart = Callable[[Sequence[Part], str, tuple[str, ...], str], Part]
"""Builds a merged part from (members, unique name, path, the group's name in asgen.toml)."""


def apply_config(
    parts: Sequence[Part], config: ModelConfig, make: MakePart, warnings: list[str]
) -> tuple[list[Part], tuple[str, ...]]:
    """Apply ``merge``, ``split`` and ``[parts.SUB-ASSEMBLY]`` of ``asgen.toml``.

    Parameters
    ----------
    parts : sequence of Part
        The parts as read (after ``exclude``).
    config : ModelConfig
        The settings.
    make : callable (members, name, path, group) -> Part
        Builds a merged part (with its kind from the settings).
    warnings : list of str
        Gets a note per merge and a warning per pattern that matches nothing.

    Returns
    -------
    parts : list of Part
        In natural name order, merged groups in place of their members.
    split : tuple of str
        The sub-assemblies ``split`` names.

    Raises
    ------
    ModelError
        A sub-assembly both merged and split, a part in two merge groups, a group whose name
        is another part's.
    """
    where = config.source or "config"
    groups = dict(sub_assemblies(parts))
    names = [p.name for p in parts]

    def matching(pattern: str, candidates: Sequence[str]) -> list[str]:
        return [c for c in candidates if fnmatch.fnmatchcase(c, pattern)]

    forced: dict[str, str] = {}  # sub-assembly -> why
    for pattern in config.merge:
        hits = matching(pattern, list(groups))
        if not hits:
            hint = (
                "; it matches parts: name a group of parts with [merge] NAME = [patterns]"
                if matching(pattern, names)
                else ""
            )
            warnings.append(f"{where}: merge pattern {pattern!r} matches no sub-assembly{hint}")
        for hit in hits:
            forced.setdefault(hit, f"merge pattern {pattern!r}")
    for settings in config.parts:
        if settings.name in groups and settings.name not in names:
            forced.setdefault(settings.name, f"[parts.{settings.name}]")
    split: list[str] = []
    for pattern in config.split:
        hits = matching(pattern, list(groups))
        if not hits:
            warnings.append(f"{where}: split pattern {pattern!r} matches no sub-assembly")
        split += [hit for hit in hits if hit not in split]
    both = [g for g in forced if g in split]
    if both:
        raise ModelError(
            f"{where}: sub-assembly {both[0]!r} is to be read as one part ({forced[both[0]]}) "
            "and kept split (split): say one of them"
        )

    owner: dict[int, str] = {}  # part index -> the merge that takes it
    merges: list[tuple[str, tuple[int, ...], tuple[str, ...], str]] = []
    for group, members in reversed(list(groups.items())):  # outermost first
        if group not in forced or any(k in owner for k in members):
            continue  # an outer merge holds it already
        level = parts[members[0]].path.index(group)
        merges.append((group, members, parts[members[0]].path[:level], forced[group]))
        owner.update(dict.fromkeys(members, group))
    for group_name, patterns in config.merge_groups:
        chosen = tuple(
            k
            for k, p in enumerate(parts)
            if any(matching(pattern, [p.name, *p.path]) for pattern in patterns)
        )
        if not chosen:
            warnings.append(f"{where}: merge.{group_name} matches no part")
            continue
        for k in chosen:
            if k in owner:
                raise ModelError(
                    f"{where}: part {names[k]!r} is in merge.{group_name} and in "
                    f"{owner[k]!r}, which is read as one part too"
                )
        owner.update(dict.fromkeys(chosen, group_name))
        common = _common_prefix([parts[k].path for k in chosen])
        merges.append((group_name, chosen, common, f"merge.{group_name}"))

    kept = [p for k, p in enumerate(parts) if k not in owner]
    taken = {p.name for p in kept}
    result = list(kept)
    for group, members, path, why in merges:
        if group in taken and why.startswith("merge."):
            raise ModelError(f"{where}: {why} is named like the part {group!r}; rename it")
        name = unique_names([group], taken=sorted(taken))[0]
        taken.add(name)
        member_parts = [parts[k] for k in members]
        result.append(make(member_parts, name, path, group))
        warnings.append(
            f"{where}: {len(members)} parts read as one part {name!r} ({why}): "
            + ", ".join(p.name for p in member_parts)
        )
    return sorted(result, key=lambda p: natural_key(p.name)), tuple(split)


def _common_prefix(paths: Sequence[tuple[str, ...]]) -> tuple[str, ...]:
    """Return the longest path all of ``paths`` begin with."""
    first = paths[0]
    for k, name in enumerate(first):
        if any(len(p) <= k or p[k] != name for p in paths):
            return first[:k]
    return first
