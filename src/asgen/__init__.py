"""asgen: multiobjective assembly sequences from assembled 3D CAD models.

The pipeline runs one way: ``model`` (load an assembly) -> ``relations`` (the
part-pair matrices) -> ``planning`` (Pareto-optimal sequences) -> ``report``.

References
----------
T. Kiyokawa, J. Takamatsu, T. Ogasawara, "Assembly Sequences Based on Multiple
Criteria Against Products with Deformable Parts", ICRA 2021.
"""

__version__ = "0.1.0"
