"""Random stacks of axis-aligned boxes: free, contact and C against exact box arithmetic."""

from __future__ import annotations

import numpy as np
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asgen.model import Assembly, Part
from asgen.relations import RelationOptions, compute_relations

CELL = 10.0


@st.composite
def box_layouts(draw: st.DrawFn) -> list[tuple[np.ndarray, np.ndarray]]:
    """3 to 5 boxes on a 10 mm grid, none overlapping, sizes 1-3 cells."""
    occupied = np.zeros((6, 6, 6), bool)
    boxes = []
    for _ in range(draw(st.integers(3, 5))):
        for _attempt in range(20):
            size = np.array([draw(st.integers(1, 3)) for _ in range(3)])
            low = np.array([draw(st.integers(0, 6 - s)) for s in size])
            cells = occupied[low[0] : low[0] + size[0], low[1] : low[1] + size[1],
                             low[2] : low[2] + size[2]]  # fmt: skip
            if not cells.any():
                cells[...] = True
                boxes.append((low * CELL, (low + size) * CELL))
                break
    return boxes


def exact_free(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """free[d, i, j] of boxes by interval arithmetic (touching and sliding allowed)."""
    n = len(lo)
    free = np.ones((6, n, n), bool)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            for axis in range(3):
                others = [k for k in range(3) if k != axis]
                overlap = np.minimum(hi[i, others], hi[j, others]) - np.maximum(
                    lo[i, others], lo[j, others])  # fmt: skip
                if (overlap <= 0).any():
                    continue
                free[2 * axis, i, j] = hi[j, axis] <= lo[i, axis]  # j behind i along +axis
                free[2 * axis + 1, i, j] = lo[j, axis] >= hi[i, axis]
    return free


def face_contacts(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs sharing a face patch of positive area, and pairs touching only along edges."""
    n = len(lo)
    face = np.zeros((n, n), bool)
    edge = np.zeros((n, n), bool)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            overlap = np.minimum(hi[i], hi[j]) - np.maximum(lo[i], lo[j])
            if (overlap < 0).any():
                continue
            touching = overlap == 0
            face[i, j] = touching.sum() == 1
            edge[i, j] = touching.sum() >= 2
    return face, edge


@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(box_layouts())
def test_boxes_match_interval_arithmetic(layout: list[tuple[np.ndarray, np.ndarray]]) -> None:
    lo = np.array([b[0] for b in layout])
    hi = np.array([b[1] for b in layout])
    parts = []
    for k, (low, high) in enumerate(layout):
        mesh = trimesh.creation.box(extents=high - low)
        mesh.apply_translation((low + high) / 2)
        parts.append(Part(f"box{k}", mesh))
    rel = compute_relations(Assembly(tuple(parts)), RelationOptions(up="+z"))
    assert (rel.free == exact_free(lo, hi)).all()
    face, edge = face_contacts(lo, hi)
    decided = ~edge
    assert (rel.contact[decided] == face[decided]).all()
    # One flat face contact: blocked towards the other box and in the two tilts; C = 5.
    assert (rel.C[face] == 5).all()
    assert not rel.insertion.any()
