"""Relations: the part-pair matrices (free, contact, cfree, C, insertion) of an assembly.

Importing this package is light: geometry libraries load only when relations are computed.
"""

from asgen.relations.values import Deformation, Frame, Relations

__all__ = ["Deformation", "Frame", "Relations"]
