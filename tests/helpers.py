"""Checks and builders the test modules share (test modules never import each other).

- ``real_model``, ``model_meta``, ``find_model``: where the real models and their ``.meta``
  folders are (``wrs2020_belt_drive`` is bundled with asgen, ``asgen/data``, and its ``.meta``
  files in ``tests/data``, so a run without ``../shared`` skips only the other real models;
  on CI, ``CI`` set, a missing real model fails instead of skipping);
- ``check_identities``: the identities every ``Relations`` satisfies, whatever the model;
- ``bits``: a boolean vector from space-separated motion or direction labels;
- ``export``, ``stack_relations``: a model folder of STL files, a tower of blocks as relations;
- ``run_asgen``, ``assert_clean_error``: the command line in a process of its own, and the
  one-line, exit 2, no-traceback error a user must get for bad input;
- ``StepAssembly``, ``brep_box``, ``brep_cylinder``, ``brep_location``: STEP files built with
  OCP (available when ``cadquery-ocp-novtk`` is installed; tests ``importorskip("OCP")``);
- ``belt_drive_model``, ``belt_drive_relations``: the bundled WRS belt drive and its relations,
  each made once per process (the ``conftest`` fixtures of the same names hand them out);
- ``scale_ring_mesh``: a ring scaled radially as a new mesh, the reference the ring search's
  in-place scaling of prepared parts is checked against;
- ``scalar_evaluation``, ``random_precedence``, ``random_free``, ``block``,
  ``random_relations_matrix``: plain-loop reference implementations of docs/design.md's
  definitions (feasibility, alpha, beta, the objectives) and random matrices to run them on;
- ``dense_order_terms``, ``dense_contact_terms``: the order terms (free directions, contacts,
  CSTD of every step) by their dense definitions over all pairs, the reference the planner's
  bitsets and sparse contact lists are checked against;
- ``dense_take_apart``: reverse disassembly testing every part at every step, the reference
  the contact-following kernel of ``disassembly.rebuild`` is checked against;
- ``mutations``, ``apply``, ``Mutation``: Hypothesis strategies that damage a valid document
  the way hostile or broken files do: a key dropped or a value replaced (by a value of another
  type, an extreme number, or a raw token no serialiser writes: NaN, Infinity, a 5000-digit
  integer, 100 000-deep nesting, a lone surrogate), or the text itself damaged (non-UTF-8
  bytes, cut short).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
import math
import os
import signal
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pytest
import trimesh
from hypothesis import strategies as st

from asgen.directions import MOTIONS
from asgen.model import Assembly, load_assembly
from asgen.relations import Relations, compute_relations

try:  # the STEP builders need OCP; the tests that use them skip without it
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_DocumentTool
except ImportError:
    pass


# --- real models ----------------------------------------------------------------------------

TESTS = Path(__file__).resolve().parent
SHARED_DATA = TESTS.parents[1] / "shared" / "data"
BUNDLED_DATA = Path(str(files("asgen") / "data"))
TEST_DATA = TESTS / "data"


def _missing(what: Path) -> NoReturn:
    if os.environ.get("CI"):
        pytest.fail(f"real model data {what} is missing on CI")
    pytest.skip(f"real model data {what} not present")


def find_model(name: str) -> Path | None:
    """Return a real model's folder: the bundled copy if asgen ships it, else ``../shared``'s;
    None when neither has it."""
    for path in (BUNDLED_DATA / name, SHARED_DATA / name):
        if path.is_dir():
            return path
    return None


def real_model(name: str) -> Path:
    """Return ``find_model(name)``; skip (fail on CI) when neither copy is there."""
    path = find_model(name)
    if path is None:
        _missing(SHARED_DATA / name)
    return path


def model_meta(name: str) -> Path:
    """Return the ``NAME.meta`` folder of a real model (references, manifest): the copy in
    ``tests/data`` if there is one, else ``../shared/data``'s; skip (fail on CI) without."""
    for path in (TEST_DATA / f"{name}.meta", SHARED_DATA / f"{name}.meta"):
        if path.is_dir():
            return path
    _missing(SHARED_DATA / f"{name}.meta")


# --- relations ------------------------------------------------------------------------------


@functools.cache
def belt_drive_model() -> Assembly:
    """The bundled WRS 2020 belt drive as loaded (read-only meshes: safe to share)."""
    return load_assembly(BUNDLED_DATA / "wrs2020_belt_drive")


@functools.cache
def belt_drive_relations() -> Relations:
    """Its relations with the default options (a frozen value with read-only arrays)."""
    return compute_relations(belt_drive_model())


def bits(labels: str, names: tuple[str, ...] = MOTIONS) -> np.ndarray:
    """Boolean vector with True at the given space-separated labels."""
    out = np.zeros(len(names), bool)
    for label in labels.split():
        out[names.index(label)] = True
    return out


def check_identities(rel: Relations) -> None:
    """The identities of the matrices (DESIGN: free and cfree mirror, C symmetric, ...)."""
    n = rel.n
    opposite = np.arange(6) ^ 1
    assert (rel.free == rel.free[opposite].transpose(0, 2, 1)).all()
    assert (rel.cfree == rel.cfree[np.arange(12) ^ 1].transpose(0, 2, 1)).all()
    assert (rel.C == rel.C.T).all() and rel.C.min() >= 0 and rel.C.max() <= 12
    assert rel.free[:, np.arange(n), np.arange(n)].all()
    assert not rel.contact.diagonal().any() and (rel.contact == rel.contact.T).all()
    assert (rel.C[~rel.contact] == 0).all()
    assert not (rel.insertion & rel.insertion.T).any()
    assert (rel.cfree[:, ~rel.contact]).all()
    assert np.isnan(rel.contact_centroid[~rel.contact]).all()
    assert np.isfinite(rel.contact_centroid[rel.contact]).all()


def stack_relations(n: int = 4) -> Relations:
    """A tower of n blocks, each resting on the one below: only -z from above assembles it."""
    free = np.ones((6, n, n), bool)
    C = np.zeros((n, n), int)
    for k in range(1, n):
        for j in range(k):
            free[5, k, j] = free[4, j, k] = False  # k cannot go down through anything below
        C[k, k - 1] = C[k - 1, k] = 5
    return Relations.from_matrices([f"block{k}" for k in range(n)], free, C=C)


def scale_ring_mesh(mesh: trimesh.Trimesh, centre: Any, normal: Any, factor: float):
    """``mesh`` scaled by ``factor`` across ``normal`` about ``centre`` (1 along it), anew."""
    normal = np.asarray(normal, float)
    along = np.outer(normal, normal)
    linear = along + factor * (np.eye(3) - along)
    vertices = (np.asarray(mesh.vertices, float) - centre) @ linear + centre
    return trimesh.Trimesh(vertices, np.asarray(mesh.faces), process=False)


# --- plain-loop references -------------------------------------------------------------------


def random_precedence(rel: Relations, rng: np.random.Generator, rate: float = 0.25) -> Relations:
    """``rel`` with random precedence pairs added: each pair consistent with one random
    ranking of the parts (so no cycle) with probability ``rate``; at least one pair."""
    n = rel.n
    rank = rng.permutation(n)
    before = (rank[:, None] < rank[None, :]) & (rng.random((n, n)) < rate)
    if n > 1 and not before.any():
        first, second = np.argsort(rank)[:2]
        before[first, second] = True
    return dataclasses.replace(rel, precedence=before, precedence_why=())


def scalar_evaluation(rel: Relations, order, dirs, connected: bool):
    """The definitions of docs/design.md, one sequence, plain loops."""
    n = rel.n
    feasible = True
    for k in range(n):
        for j in range(k):
            if not rel.free[dirs[k] ^ 1, order[k], order[j]]:
                feasible = False
        if connected and k > 0 and not any(rel.contact[order[k], order[j]] for j in range(k)):
            feasible = False
    position = {part: k for k, part in enumerate(order)}
    for a in range(n):
        for b in range(n):
            if rel.precedence[a, b] and position[a] > position[b]:
                feasible = False
    alpha = beta = 0
    for i in range(n):
        for j in range(n):
            if rel.insertion[i, j]:
                if position[j] < position[i]:
                    alpha += 1
                else:
                    beta += 1
    r = sum(1 for k in range(1, n) if dirs[k] != dirs[k - 1])
    cstd = [sum(int(rel.C[order[j], order[k]]) for j in range(k)) for k in range(n)]
    h = max(cstd[1:], default=0)
    f1 = 2 * n + alpha - beta - r if feasible else n / 2
    f2 = 12 * (n - 1) - h if feasible else 0
    return feasible, alpha, beta, r, cstd, h, f1, f2


def dense_order_terms(rel: Relations, orders) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``allowed, touch, cstd (p, n)`` of ``fitness.OrderTerms`` over all pairs of each order.

    Position-space matrices ``M[order][:, order]`` masked to the earlier steps: bit d of
    ``allowed`` when no earlier part blocks the step along d, ``touch`` when one touches it
    (true at step 0), ``cstd`` the sum of ``C`` over them.
    """
    o = np.atleast_2d(np.asarray(orders, np.int64))
    p, n = o.shape
    earlier = np.tri(n, n, -1, dtype=bool)  # [k, j]: step j comes before step k
    allowed = np.zeros((p, n), np.uint8)
    touch = np.zeros((p, n), bool)
    cstd = np.zeros((p, n), np.int64)
    for r, row in enumerate(o):
        pairs = np.ix_(row, row)
        for d in range(6):
            hit = (~rel.free[d ^ 1][pairs] & earlier).any(axis=1)
            allowed[r] |= np.where(hit, 0, 1 << d).astype(np.uint8)
        touch[r] = (rel.contact[pairs] & earlier).any(axis=1)
        cstd[r] = (rel.C[pairs].astype(np.int64) * earlier).sum(axis=1)
    touch[:, :1] = True
    return allowed, touch, cstd


def dense_contact_terms(rel: Relations) -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    """A stand-in for ``sparse.contact_terms`` that ignores its lists and uses the dense pairs."""

    def terms(_contacts: object, orders: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _, touch, cstd = dense_order_terms(rel, orders)
        return touch, cstd

    return terms


def dense_take_apart(
    tables: Any,
    orders: np.ndarray,
    start: np.ndarray,
    stop: np.ndarray,
    connected: bool,
    free_last: bool = False,
    regrows: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Reverse disassembly as the planner did it before its work followed the contacts:
    every step tests every part of every row for a free direction, a leaf and no waiting.

    The reference ``disassembly.rebuild``'s orders and completeness are checked against
    (the same tables, tree and fallback; only the choice of the part is done densely). It
    has the signature of ``disassembly._take_apart``, so a plan can be made with it.
    """
    from asgen.planning.disassembly import _unstick
    from asgen.planning.trees import Trees

    o = np.asarray(orders, np.int64)
    n, p = len(tables.contact), len(o)
    fields, retired = tables.fields, tables.retired
    blocks = fields.pack(tables.blocked.transpose(2, 1, 0).astype(np.int64))  # (x, k, words)
    width = stop - start
    sort = np.argsort(-width, kind="stable")
    o, first, last, width = o[sort], start[sort], stop[sort], width[sort]
    active = np.searchsorted(-width, -np.arange(int(width.max(initial=0))), side="left")
    rows = np.arange(p)
    key = np.empty((p, n), np.int64)
    key[rows[:, None], o] = np.arange(1, n + 1)[None, :]
    loose = (key > first[:, None]) & (key <= last[:, None])
    after = key > last[:, None]
    gone = after.astype(np.int64)
    per_direction = np.stack([gone @ tables.blocked[e].T.astype(np.int64) for e in range(6)], -1)
    count = fields.pack(tables.total[None] - per_direction)
    count[~loose] += retired
    waiting = (~after).astype(np.int64) @ tables.later
    out = o.copy()
    complete = np.ones(p, bool)
    tree = None
    if connected:
        late = fields.zero(count) & loose & (waiting == 0) if free_last else None
        tree = Trees.grow(tables.contact, ~loose & ~after, loose, key, late, order=tables)
        complete &= tree.spans
        tree.drop(np.flatnonzero(~tree.spans))
    for i, a in enumerate(active.tolist()):
        r = rows[:a]
        free = fields.zero(count[:a]) & (waiting[:a] == 0)
        candidate = free if tree is None else free & tree.leaves(a)
        score = candidate * key[:a]
        x = score.argmax(axis=1)
        if not score[r, x].all():
            stuck = score[r, x] == 0
            grow = regrows is None or regrows > 0
            x, broken = _unstick(tables, tree, loose[:a], key[:a], free, x, stuck, grow)
            complete[:a] &= ~broken
            if tree is not None and regrows is not None:
                regrows -= 1
        out[r, last[:a] - 1 - i] = x
        count[:a] -= blocks[x]
        count[r, x] += retired
        loose[r, x] = False
        waiting[:a] -= tables.later[x]
        if tree is not None:
            tree.remove(r, x)
    unsort = np.argsort(sort)
    return out[unsort], complete[unsort]


def block(free: np.ndarray, k: int, d: int, j: int) -> None:
    """Part k moved along direction d hits part j (and j moved the other way hits k)."""
    free[d, k, j] = free[d ^ 1, j, k] = False


def random_free(n: int, rng: np.random.Generator, p_free: float) -> np.ndarray:
    """Random ``(6, n, n)`` free matrices with the identity (not geometric: any blocking)."""
    upper = rng.random((6, n, n)) < p_free
    free = np.ones((6, n, n), bool)
    iu = np.triu_indices(n, 1)
    for d in range(6):
        free[d][iu] = upper[d][iu]
        free[d ^ 1].T[iu] = upper[d][iu]
    return free


def random_relations_matrix(n: int, rng: np.random.Generator) -> Relations:
    """Random matrices satisfying the identities (not geometric: any pattern of blocks)."""
    free = rng.random((6, n, n)) < 0.8
    for d in (1, 3, 5):
        free[d] = free[d - 1].T
    free[:, np.arange(n), np.arange(n)] = True
    contact = np.triu(rng.random((n, n)) < 0.5, 1)
    contact = contact | contact.T
    C = np.triu(np.where(contact, rng.integers(1, 13, (n, n)), 0), 1)
    pairs = np.triu(rng.random((n, n)) < 0.2, 1)
    flip = rng.random((n, n)) < 0.5
    insertion = (pairs & ~flip) | (pairs & flip).T
    return Relations.from_matrices(
        [f"p{i}" for i in range(n)], free, C=C + C.T, insertion=insertion, contact=contact
    )


# --- damaged documents ------------------------------------------------------------------------

JsonPath = tuple[str | int, ...]

VALUES: list[Any] = [
    None,
    True,
    False,
    0,
    -1,
    13,
    1.5,
    -0.0,
    1e73,
    -1e73,
    1e-300,
    2**63,
    -(2**63) - 1,
    2**64,
    "",
    "x",
    "+x",
    "0" * 40,
    "é" * 300,
    "a" * 5000,
    [],
    {},
    [1, 2],
    [[1, 2, 3]],
    {"a": 1},
    [None],
]
"""Replacement values that a JSON writer can write."""

RAW_JSON = {
    "NaN": "NaN",
    "Infinity": "Infinity",
    "-Infinity": "-Infinity",
    "overflow": "1e400",
    "5000 digits": "9" * 5000,
    "deep": "[" * 100_000 + "]" * 100_000,
    "deep objects": '{"a":' * 20_000 + "1" + "}" * 20_000,
    "lone surrogate": '"\\udcff"',
}
"""Replacement tokens written into the text as they are."""


@dataclass(frozen=True)
class Mutation:
    """One damage: ``kind`` at ``path`` with ``value`` (a raw token's text for ``raw``)."""

    kind: str  # drop | replace | raw | bytes | truncate
    path: JsonPath = ()
    value: Any = None
    at: float = 0.0  # where in the text (fraction) for bytes and truncate

    def __repr__(self) -> str:  # short, for hypothesis' falsifying example
        shown = repr(self.value)
        return f"Mutation({self.kind}, {self.path}, {shown[:40]}, at={self.at:.3f})"


def paths(document: Any) -> list[JsonPath]:
    """Every path into ``document`` (containers and leaves), the root excluded."""
    out: list[JsonPath] = []
    stack: list[tuple[JsonPath, Any]] = [((), document)]
    while stack:
        where, value = stack.pop()
        items = (
            value.items()
            if isinstance(value, dict)
            else enumerate(value)
            if isinstance(value, list)
            else ()
        )
        for key, child in items:
            out.append((*where, key))
            stack.append(((*where, key), child))
    return sorted(out, key=repr)


def mutations(document: Any, only: str | None = None) -> st.SearchStrategy[Mutation]:
    """Strategy of mutations of ``document`` (of its field ``only``, if given).

    The place is drawn in two stages, a top-level key first and then a path under it, so
    that every field of the document is damaged as often, however many numbers it holds
    (relations.json's support block has thousands).
    """
    every = paths(document)
    under: dict[Any, list[JsonPath]] = {}
    for path in every:
        if only is None or path[0] == only:
            under.setdefault(path[0] if only is None else path[:2], []).append(path)
    groups = [under[key] for key in sorted(under, key=repr)]
    where = st.sampled_from(groups).flatmap(st.sampled_from)
    return st.one_of(
        st.builds(Mutation, st.just("drop"), where),
        st.builds(Mutation, st.just("replace"), where, st.sampled_from(VALUES)),
        st.builds(Mutation, st.just("raw"), where, st.sampled_from(sorted(RAW_JSON.values()))),
        st.builds(
            Mutation,
            st.just("bytes"),
            st.just(()),
            st.sampled_from([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x00", b"\xfe\xff"]),
            st.floats(0, 1),
        ),
        st.builds(Mutation, st.just("truncate"), st.just(()), st.none(), st.floats(0, 1)),
    )


_PLACEHOLDER = "__asgen_raw_token__"


def apply(
    document: Any,
    mutation: Mutation,
    dumps: Callable[[Any], str] = lambda d: json.dumps(d, indent=1),
    raw_placeholder: Callable[[str], str] = json.dumps,
) -> bytes:
    """Return the bytes of ``document`` damaged by ``mutation``."""
    data = copy.deepcopy(document)
    if mutation.kind in ("drop", "replace", "raw"):
        *parent_path, key = mutation.path
        parent = data
        for step in parent_path:
            parent = parent[step]
        if mutation.kind == "drop":
            del parent[key]
        else:
            parent[key] = _PLACEHOLDER if mutation.kind == "raw" else mutation.value
    text = dumps(data)
    if mutation.kind == "raw":
        text = text.replace(raw_placeholder(_PLACEHOLDER), mutation.value, 1)
    raw = text.encode("utf-8", "surrogatepass")
    cut = math.floor(mutation.at * len(raw))
    if mutation.kind == "bytes":
        raw = raw[:cut] + mutation.value + raw[cut:]
    elif mutation.kind == "truncate":
        raw = raw[:cut]
    return raw


# --- files and processes --------------------------------------------------------------------


def export(assembly: Assembly, folder: Path) -> Path:
    """Write every part of ``assembly`` as ``folder/NAME.stl``; return ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    for part in assembly.parts:
        part.mesh.export(folder / f"{part.name}.stl")
    return folder


def run_asgen(
    *args: str | Path,
    cwd: Path,
    env: dict[str, str | None] | None = None,
    hangup: signal.Handlers = signal.SIG_DFL,
) -> subprocess.CompletedProcess[str]:
    """Run the ``asgen`` command line as a user would, in a process of its own.

    ``env`` sets variables over the current environment (a None value unsets one).
    ``hangup`` is the process's SIGHUP disposition: the default action, whatever the tests
    run under (``nohup`` ignores it), or ``SIG_IGN`` as under ``nohup``.
    """
    environment = None
    if env:
        merged = {**os.environ, **env}
        environment = {name: value for name, value in merged.items() if value is not None}
    return subprocess.run(
        [sys.executable, "-m", "asgen", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
        env=environment,
        # only where the disposition differs (preexec_fn forks the slow way, in Python)
        preexec_fn=None
        if signal.getsignal(signal.SIGHUP) == hangup
        else lambda: signal.signal(signal.SIGHUP, hangup),
    )


def assert_clean_error(result: subprocess.CompletedProcess[str], *words: str) -> None:
    """Exit 2 with one line on stderr, no traceback, naming each of ``words``."""
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]


# --- STEP files built with OCP --------------------------------------------------------------


def brep_box(x0: float, y0: float, z0: float, dx: float, dy: float, dz: float):
    return BRepPrimAPI_MakeBox(gp_Pnt(x0, y0, z0), dx, dy, dz).Shape()


def brep_cylinder(x: float, y: float, z0: float, radius: float, height: float):
    return BRepPrimAPI_MakeCylinder(
        gp_Ax2(gp_Pnt(x, y, z0), gp_Dir(0, 0, 1)), radius, height
    ).Shape()


def brep_location(move=(0.0, 0.0, 0.0), turn_z_deg: float = 0.0):
    """Rotate about z first, then translate."""
    t = gp_Trsf()
    t.SetTranslation(gp_Vec(*move))
    r = gp_Trsf()
    r.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), math.radians(turn_z_deg))
    t.Multiply(r)
    return TopLoc_Location(t)


class StepAssembly:
    """An XCAF document: named shapes, named instances, nested sub-assemblies."""

    def __init__(self, name: str = "product") -> None:
        self.doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
        self.tool = XCAFDoc_DocumentTool.ShapeTool_s(self.doc.Main())
        self.root = self.assembly(name)

    def assembly(self, name: str):
        label = self.tool.NewShape()
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
        return label

    def shape(self, name: str, shape):
        label = self.tool.AddShape(shape, False)
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
        return label

    def place(self, parent, child, name: str | None = None, where=None):
        component = self.tool.AddComponent(parent, child, where or TopLoc_Location())
        if name is not None:
            TDataStd_Name.Set_s(component, TCollection_ExtendedString(name))
        return component

    def write(self, path: Path) -> Path:
        from asgen.model.step import silenced_stdout

        self.tool.UpdateAssemblies()
        writer = STEPCAFControl_Writer()
        writer.SetNameMode(True)
        with silenced_stdout():
            assert writer.Transfer(self.doc, STEPControl_AsIs)
            writer.Write(str(path))
        return path


def without_timings(text: str) -> dict[str, Any]:
    """Return a plan.json text as data with its ``"timings"`` block (seconds) removed."""
    data = json.loads(text)
    del data["timings"]
    return data


# --- the report's tower --------------------------------------------------------------------

DOWN = [0.0, 0.0, -1.0]  # -z in the model frame (up +z): the part comes down from above


def box_at(size: Any, low: Any) -> trimesh.Trimesh:
    """A box of extents ``size`` whose lowest corner is ``low``."""
    mesh = trimesh.creation.box(extents=size)
    mesh.apply_translation(np.asarray(low, float) + np.asarray(size, float) / 2)
    return mesh


def tower() -> tuple[Any, Any]:
    """The report tests' scene and plan: three 10 x 10 x 10 boxes stacked along z (model =
    assembly frame), built bottom up."""
    from asgen.relations.values import Frame
    from asgen.report.scene import ShownPlan, build_scene

    meshes = [box_at((10, 10, 10), (0, 0, 10 * k)) for k in range(3)]
    scene = build_scene(meshes, ["base", "middle", "top"], ["rigid", "ring", "rigid"], Frame("+z"))
    plan = ShownPlan(
        order=[0, 1, 2],
        vectors=[DOWN, DOWN, [0.0, 1.0, 0.0]],
        cstd=[0, 4, 5],
        manual=[False, False, False],
        fitness=(5.0, 19.0),
        label="tower",
        touches=((), (0,), (1,)),
    )
    return scene, plan
