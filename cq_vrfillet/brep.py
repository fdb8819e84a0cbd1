"""Small B-rep helpers shared by the modules that work on OCCT shapes."""

from __future__ import annotations

from typing import List, Sequence

from OCP.BRep import BRep_Builder
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape


def subshapes(shape: TopoDS_Shape, kind) -> List[TopoDS_Shape]:
    """Distinct sub-shapes of one kind, in OCCT's map order (stable for a given shape)."""
    shape_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, shape_map)
    cast = {TopAbs_FACE: TopoDS.Face_s, TopAbs_EDGE: TopoDS.Edge_s, TopAbs_VERTEX: TopoDS.Vertex_s}.get(kind)
    items = [shape_map.FindKey(i) for i in range(1, shape_map.Extent() + 1)]
    return [cast(s) for s in items] if cast else items


def compound(shapes: Sequence[TopoDS_Shape]) -> TopoDS_Shape:
    """The shapes as one compound (shared, not copied)."""
    made = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(made)
    for shape in shapes:
        builder.Add(made, shape)
    return made
