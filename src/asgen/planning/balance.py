"""Force balance of one rigid part on its contacts under gravity (first-order statics).

The part weighs 1 (its weight acts at ``centre`` along -z). At contact point ``p`` with unit
normal ``n`` (from the part into the fixed body it touches), the body can push the part
along ``-n`` (frictionless), or anywhere in the Coulomb cone of coefficient ``mu`` about
``-n``, replaced by the inscribed pyramid of ``cone_edges`` edges ``-n + mu t_e`` (friction is
under-estimated by at most ``1 - cos(pi / cone_edges)``, 7.6 % with 8). The part is
*balanced* when non-negative weights of these forces give zero net force and zero net
moment with its weight: six equations, moments about the centre divided by the part's size.
By Farkas' lemma, exactly when no infinitesimal twist that every contact allows lowers the
centre of mass (the first-order test of Mattikalli, Baraff and Khosla).

A part balanced on a point or an edge (a pin on its tip) passes that test but topples at the
slightest disturbance, which first-order statics cannot see. So the balance is required
for the centre moved by ``margin`` times the part's size along +x, -x, +y and -y (when the
margin is not 0). The centres that can be balanced form a convex set, so the part then
balances for every centre in that diamond, its own centre included.

``balance`` decides it by non-negative least squares (``scipy.optimize.nnls``, an active-set
method that ends with the exact solution): balanced when the residual force and moment of
each of the four balances is at most ``TOLERANCE`` (of the weight). ``least_force_balance``
finds, by linear programming (HiGHS dual simplex), the balances of least total contact
force, whose loads say which contacts carry the part.

References
----------
R. Mattikalli, D. Baraff, P. Khosla, B. Repetto, "Gravitational stability of frictionless
assemblies", IEEE Transactions on Robotics and Automation 11(3), 1995; R. Mattikalli,
D. Baraff, P. Khosla, "Finding all stable orientations of assemblies with friction", IEEE
Transactions on Robotics and Automation 12(2), 1996.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

#: Largest residual force (and moment over size) of a balance, as a share of the weight.
TOLERANCE = 1e-6
#: Contact forces whose upward component is below this cannot carry weight.
_LIFT = 1e-9
_SHIFTS = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])


def balance(
    points: npt.NDArray[np.float64],
    normals: npt.NDArray[np.float64],
    centre: npt.NDArray[np.float64],
    size: float,
    friction: float = 0.0,
    margin: float = 0.0,
    cone_edges: int = 8,
) -> npt.NDArray[np.float64] | None:
    """Contact loads that balance a unit weight at ``centre``, or None when none do.

    Parameters
    ----------
    points, normals : (q, 3) float
        Contact points and unit normals from the part into the fixed bodies.
    centre : (3,) float
        Centre of mass.
    size : float
        Length scale of the part: moments are divided by it, the margin is a share of it.
    friction : float
        Coulomb coefficient (0: frictionless).
    margin : float
        Share of ``size`` by which the centre is moved for the four balances (module
        docstring); 0 balances the centre itself only.
    cone_edges : int
        Edges of each friction pyramid.

    Returns
    -------
    (q,) float or None
        The load each point carries (the sum of its pyramid's edge weights), averaged over
        the four balances (a balance of the centre itself: the shifts cancel).

    Examples
    --------
    A unit square resting on its corners, centre above its middle and above a corner:

    >>> import numpy as np
    >>> corners = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    >>> down = np.tile([0.0, 0, -1], (4, 1))
    >>> load = balance(corners, down, np.array([0.5, 0.5, 1]), 1.0, margin=0.01)
    >>> round(float(load.sum()), 6), bool((load > 0).all())
    (1.0, True)
    >>> balance(corners, down, np.array([0.0, 0.0, 1]), 1.0) is not None  # on the corner
    True
    >>> balance(corners, down, np.array([0.0, 0.0, 1]), 1.0, margin=0.01) is None
    True
    """
    blocks = balance_blocks(points, normals, centre, size, friction, margin, cone_edges)
    if blocks is None:
        return None
    solved = nnls_balances(blocks)
    if solved is None:  # iteration limit: let the linear programme decide
        return least_force_balance(points, normals, centre, size, friction, margin, cone_edges)
    weights, failed = solved
    if failed is not None:
        return None
    return _loads(np.array(weights), len(points))


UNIT_WEIGHT = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
"""The wrench the contact forces must balance: a unit weight, no moment."""


def nnls_balances(
    blocks: Sequence[npt.NDArray[np.float64]] | npt.NDArray[np.float64],
) -> tuple[list[npt.NDArray[np.float64]], tuple[int, npt.NDArray[np.float64]] | None] | None:
    """Solve each balance ``blocks[k] @ x = UNIT_WEIGHT, x >= 0`` by non-negative least squares.

    Parameters
    ----------
    blocks : sequence of (6, m) float
        One block per centre (``balance_blocks``).

    Returns
    -------
    (weights, failed) or None
        The weights of the blocks solved, in order, and ``(k, residual (6,))`` of the first
        whose residual is above ``TOLERANCE`` (then the later ones are not solved), or None
        for no failure; None instead of the pair when NNLS hits its iteration limit.
    """
    from scipy.optimize import nnls

    weights: list[npt.NDArray[np.float64]] = []
    for k, block in enumerate(blocks):
        try:
            x, residual = nnls(block, UNIT_WEIGHT)
        except RuntimeError:
            return None
        if residual > TOLERANCE:
            return weights, (k, UNIT_WEIGHT - block @ x)
        weights.append(x)
    return weights, None


def least_force_balance(
    points: npt.NDArray[np.float64],
    normals: npt.NDArray[np.float64],
    centre: npt.NDArray[np.float64],
    size: float,
    friction: float = 0.0,
    margin: float = 0.0,
    cone_edges: int = 8,
) -> npt.NDArray[np.float64] | None:
    """``balance`` with each balance of least total contact force (a linear programme).

    Returns the averaged loads as ``balance`` does, or None when HiGHS finds no balance
    (to its feasibility tolerance of 1e-7); a deterministic vertex of the programme.

    Examples
    --------
    A block on a floor that also touches a wall: the wall carries nothing.

    >>> import numpy as np
    >>> points = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0.5, 0.5]])
    >>> normals = np.array([[0.0, 0, -1]] * 4 + [[1.0, 0, 0]])
    >>> least_force_balance(points, normals, np.array([0.5, 0.5, 0.5]), 1.0)[4]
    np.float64(0.0)
    """
    from scipy.optimize import linprog
    from scipy.sparse import block_diag

    blocks = balance_blocks(points, normals, centre, size, friction, margin, cone_edges)
    if blocks is None:
        return None
    m = blocks[0].shape[1]
    result = linprog(
        np.ones(m * len(blocks)),
        A_eq=block_diag(blocks, format="csc"),
        b_eq=np.tile(UNIT_WEIGHT, len(blocks)),
        bounds=(0, None),
        method="highs-ds",
        options={"presolve": False},
    )
    if result.status != 0:
        return None
    return _loads(np.asarray(result.x, np.float64).reshape(len(blocks), m), len(points))


def balance_blocks(
    points: npt.NDArray[np.float64],
    normals: npt.NDArray[np.float64],
    centre: npt.NDArray[np.float64],
    size: float,
    friction: float,
    margin: float,
    cone_edges: int,
) -> list[npt.NDArray[np.float64]] | None:
    """Build the ``(6, q * edges)`` balance matrices, one per centre (None: nothing lifts)."""
    q = len(points)
    if q == 0:
        return None
    edges = cone_edges if friction > 0 else 1
    forces = np.broadcast_to(-normals[:, None, :], (q, edges, 3)).copy()
    if friction > 0:
        t1, t2 = _tangents(normals)
        angle = 2 * np.pi * np.arange(edges) / edges
        forces += friction * (
            np.cos(angle)[None, :, None] * t1[:, None, :]
            + np.sin(angle)[None, :, None] * t2[:, None, :]
        )
    forces = forces.reshape(-1, 3)
    if forces[:, 2].max() <= _LIFT:
        return None  # nothing can push it up
    at = np.repeat(points, edges, axis=0)
    centres = centre + _SHIFTS * (margin * size) if margin > 0 else centre[None, :]
    return [np.concatenate([forces.T, np.cross((at - c) / size, forces).T]) for c in centres]


def _loads(weights: npt.NDArray[np.float64], q: int) -> npt.NDArray[np.float64]:
    """Per-point loads from the edge weights ``(blocks, q * edges)``, averaged over blocks."""
    return weights.reshape(len(weights), q, -1).sum(axis=2).mean(axis=0)


def _tangents(
    normals: npt.NDArray[np.float64],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Two unit tangents per normal, spanning the plane across it (deterministic)."""
    helper = np.eye(3)[np.argmin(np.abs(normals), axis=1)]
    t1 = np.cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(normals, t1)
