"""Small B-rep helpers shared by the modules that work on OCCT shapes."""

from __future__ import annotations

from typing import List, Sequence

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Edge, TopoDS_Face, TopoDS_Shape

from .errors import TopologyError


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


def pcurve_adaptor(edge: TopoDS_Edge, face: TopoDS_Face) -> BRepAdaptor_Curve2d:
    """The adaptor of an edge's pcurve on a face; TopologyError, naming the edge by its
    middle, where it has none there (OCCT makes a plane's on the fly, no other's, and an
    adaptor on a missing one reads freed memory: the process dies)."""
    if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0) is None:
        curve = BRepAdaptor_Curve(edge)
        middle = [round(c, 6) for c in curve.Value(0.5 * (curve.FirstParameter() + curve.LastParameter())).Coord()]
        raise TopologyError(f"the edge through {middle} has no pcurve on a face it bounds")
    return BRepAdaptor_Curve2d(edge, face)
