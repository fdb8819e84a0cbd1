"""The radius law of each blend face, kept with the face and written into STEP files.

A blend face's geometry holds its radius and θ at every cross section, but not the law
that ties them: :func:`cq_vrfillet.check.continuity` can only measure the law residual
|r − law(θ)| / r of a face whose law it knows.  So the law is recorded:

- in memory, for each blend face :func:`cq_vrfillet.vr_fillet` puts into its result,
  by the face's surface (the OCCT object, which the face keeps through later work on
  other faces of the part, copies and moves); the newest ``RECORDS_KEPT`` are kept;
- in a STEP file, as the name of each blend face's ``ADVANCED_FACE``
  (``"cq_vrfillet law: arc_length(L=1.0)"``, the law's :attr:`RadiusLaw.record`),
  written by :func:`export_step` and read back, into the memory record, by
  :func:`import_step`.  Other systems read the file as any STEP file; a face name is
  plain STEP (a representation item's name).

Example::

    import cadquery as cq
    import cq_vrfillet as vr

    part = cq.Workplane().box(20, 20, 5).edges("|Z").vrfillet(vr.laws.chord(3.0))
    vr.export_step(part, "part.step")
    report = vr.check.continuity(vr.import_step("part.step"))
    report.law_residuals  # one per blend face, against chord(W=3.0)

A law given by its own f (``RadiusLaw(c, f)``) has no text, so it is recorded in memory
only, and a STEP file gets no name for its faces.
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Any, Iterable, List, Optional, Tuple, Union

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.Interface import Interface_Static
from OCP.STEPCAFControl import STEPCAFControl_Controller, STEPCAFControl_Reader, STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_StepModelType
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDF import TDF_Label, TDF_LabelSequence
from OCP.TDocStd import TDocStd_Document
from OCP.TopAbs import TopAbs_FACE
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape
from OCP.XCAFDoc import XCAFDoc_DocumentTool

from .brep import subshapes
from .errors import LawError, StepFileError
from .laws import RadiusLaw, from_record

__all__ = ["record_law", "recorded_law", "export_step", "import_step", "NAME_PREFIX", "RECORDS_KEPT"]

#: how a blend face's name in a STEP file starts; the law's record follows
NAME_PREFIX = "cq_vrfillet law: "

#: how many blend faces' laws are kept in memory (the newest); each entry holds the face's
#: surface, so that its address is not reused while the entry lives
RECORDS_KEPT = 4096

_laws: "OrderedDict[int, Tuple[object, RadiusLaw]]" = OrderedDict()


def _topods(shape: Any) -> TopoDS_Shape:
    topo = getattr(shape, "wrapped", shape)
    if hasattr(topo, "val") and not isinstance(topo, TopoDS_Shape):  # a cq.Workplane
        return _topods(topo.val())
    if not isinstance(topo, TopoDS_Shape) or topo.IsNull():
        raise StepFileError(f"expected a shape (cq Shape or Workplane, build123d Shape or TopoDS_Shape), "
                            f"got {type(shape).__name__}")
    return topo


def record_law(faces: Iterable[Any], law: RadiusLaw) -> None:
    """Record ``law`` as the radius law of each of ``faces`` (cq or build123d faces, or
    ``TopoDS_Face``): by each face's surface, which OCP hands back as the same object
    while the record holds it."""
    for face in faces:
        surface = BRep_Tool.Surface_s(TopoDS.Face_s(_topods(face)))
        _laws[id(surface)] = (surface, law)
        _laws.move_to_end(id(surface))
    while len(_laws) > RECORDS_KEPT:
        _laws.popitem(last=False)


def recorded_law(face: Any) -> Optional[RadiusLaw]:
    """The radius law recorded for a face (by :func:`record_law`, which ``vr_fillet`` and
    :func:`import_step` call), or None."""
    surface = BRep_Tool.Surface_s(TopoDS.Face_s(_topods(face)))
    entry = _laws.get(id(surface))
    return entry[1] if entry is not None and entry[0] is surface else None


class _Statics:
    """OCCT's global STEP settings changed for one write or read, and put back after it
    (even when it raises): names of sub-shapes are off by default."""

    def __init__(self, **values: int) -> None:
        STEPCAFControl_Controller.Init_s()  # registers the XDE settings, once per process
        self.values = {key.replace("_", "."): value for key, value in values.items()}

    def __enter__(self) -> "_Statics":
        self.old = {key: Interface_Static.IVal_s(key) for key in self.values}
        for key, value in self.values.items():
            Interface_Static.SetIVal_s(key, value)
        return self

    def __exit__(self, *exc: object) -> None:
        for key, value in self.old.items():
            Interface_Static.SetIVal_s(key, value)


def export_step(shape: Any, path: Union[str, Path]) -> int:
    """Write a shape to a STEP file (AP214, as CadQuery's export), each blend face whose
    law is recorded named by it; returns how many faces were named.

    Args:
        shape: a ``cq.Workplane`` (its first object), a cq or build123d Shape, or a
            ``TopoDS_Shape``.
        path: the file to write.

    Raises:
        StepFileError: for a non-shape, or when OCCT cannot transfer or write it.

    Example:
        >>> vr.export_step(cq.Workplane().box(2, 2, 2).edges("|Z").vrfillet(vr.laws.constant(0.5)),
        ...                "box.step")  # doctest: +SKIP
        4
    """
    topo = _topods(shape)
    document = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    label = shapes.AddShape(topo, False)
    named = 0
    for face in subshapes(topo, TopAbs_FACE):
        law = recorded_law(face)
        if law is None or law.record is None:
            continue
        sub = shapes.AddSubShape(label, face)
        if sub.IsNull():
            continue
        TDataStd_Name.Set_s(sub, TCollection_ExtendedString(NAME_PREFIX + law.record))
        named += 1
    with _Statics(write_stepcaf_subshapes_name=1):
        writer = STEPCAFControl_Writer()
        writer.SetNameMode(True)
        if not writer.Transfer(document, STEPControl_StepModelType.STEPControl_AsIs):
            raise StepFileError(f"OCCT could not transfer the shape to STEP for {str(path)!r}")
        status = writer.Write(str(path))
    if status != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise StepFileError(f"OCCT could not write the STEP file {str(path)!r}: {status.name}")
    return named


def import_step(path: Union[str, Path]):
    """Read a STEP file as a ``cq.Shape`` (a compound when it holds several shapes), and
    record the law of each face named by :func:`export_step`.

    Raises:
        StepFileError: when the file cannot be read or holds no shape, or a face's name
            starts as a law record but names no law (the face and the name are said).
    """
    import cadquery as cq

    document = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    with _Statics(read_stepcaf_subshapes_name=1):
        reader = STEPCAFControl_Reader()
        reader.SetNameMode(True)
        if reader.ReadFile(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone:
            raise StepFileError(f"cannot read the STEP file {str(path)!r}")
        if not reader.Transfer(document):
            raise StepFileError(f"OCCT could not transfer the STEP file {str(path)!r}")
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    free = TDF_LabelSequence()
    shapes.GetFreeShapes(free)
    tops = [top for top in (shapes.GetShape_s(free.Value(k)) for k in range(1, free.Length() + 1)) if not top.IsNull()]
    if not tops:
        raise StepFileError(f"the STEP file {str(path)!r} holds no shape")
    for k in range(1, free.Length() + 1):
        for face, name in _named_faces(shapes, free.Value(k)):
            if not name.startswith(NAME_PREFIX):
                continue
            try:
                law = from_record(name[len(NAME_PREFIX):])
            except LawError as exc:
                raise StepFileError(f"the STEP file {str(path)!r}: a face named {name!r} names no law ({exc})") \
                    from None
            record_law([face], law)
    if len(tops) == 1:
        return cq.Shape.cast(tops[0])
    compound = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(compound)
    for top in tops:
        builder.Add(compound, top)
    return cq.Shape.cast(compound)


def _named_faces(shapes, label: TDF_Label) -> List[Tuple[TopoDS_Shape, str]]:
    """The faces named among a shape label's sub-shapes (and its components')."""
    found = []
    subs = TDF_LabelSequence()
    shapes.GetSubShapes_s(label, subs)
    components = TDF_LabelSequence()
    shapes.GetComponents_s(label, components, True)
    for k in range(1, subs.Length() + 1):
        sub = subs.Value(k)
        # OCP's FindAttribute crashes on a label without the attribute (a colour's, in
        # other systems' files): asked first
        if not sub.IsAttribute(TDataStd_Name.GetID_s()):
            continue
        name = TDataStd_Name()
        shape = shapes.GetShape_s(sub)
        if sub.FindAttribute(TDataStd_Name.GetID_s(), name) and not shape.IsNull() \
                and shape.ShapeType() == TopAbs_FACE:
            found.append((TopoDS.Face_s(shape), name.Get().ToExtString()))
    for k in range(1, components.Length() + 1):
        referred = TDF_Label()
        if shapes.GetReferredShape_s(components.Value(k), referred):
            found.extend(_named_faces(shapes, referred))
    return found
