"""Everyday CadQuery parts and the edge selections their users fillet, for the suite
(``tests/test_everyday.py``) and the benchmark that runs them all against OCCT's fillet
(``benchmarks/everyday.py``).

Each entry: a name, the part (a function making the Workplane), the selection (a
function of the part's Workplane), and the radius.  The selections are what a user
writes: ``edges()`` of a part with holes and rounds (its seams and smooth edges among
them), a face's edges, a direction's.
"""

from __future__ import annotations

import math
from typing import Callable, List, NamedTuple

import cadquery as cq


class Everyday(NamedTuple):
    name: str
    part: Callable[[], cq.Workplane]
    pick: Callable[[cq.Workplane], cq.Workplane]
    radius: float


def plate_with_hole() -> cq.Workplane:
    return cq.Workplane().box(30, 20, 5).faces(">Z").workplane().hole(6)


def rounded_plate_with_holes() -> cq.Workplane:
    return cq.Workplane().box(30, 20, 5).edges("|Z").fillet(3).faces(">Z").workplane().rarray(15, 8, 2, 2).hole(3)


def counterbored() -> cq.Workplane:
    return cq.Workplane().box(30, 30, 8).faces(">Z").workplane().cboreHole(5, 10, 3)


def countersunk() -> cq.Workplane:
    return cq.Workplane().box(30, 30, 8).faces(">Z").workplane().cskHole(5, 10, 82)


def slotted_plate() -> cq.Workplane:
    return cq.Workplane().box(40, 20, 5).faces(">Z").workplane().slot2D(20, 6).cutThruAll()


def bracket() -> cq.Workplane:
    return cq.Workplane("XZ").polyline([(0, 0), (30, 0), (30, 4), (4, 4), (4, 25), (0, 25)]).close().extrude(20)


def round_boss() -> cq.Workplane:
    return cq.Workplane().box(30, 30, 4).faces(">Z").workplane().circle(6).extrude(8)


def tube() -> cq.Workplane:
    return cq.Workplane().circle(10).circle(7).extrude(20)


def flange() -> cq.Workplane:
    return (cq.Workplane().circle(20).extrude(4).faces(">Z").workplane().circle(8).extrude(15)
            .faces(">Z").workplane().hole(8))


def pocketed() -> cq.Workplane:
    return cq.Workplane().box(30, 20, 8).faces(">Z").workplane().rect(14, 8).cutBlind(-4)


def cylinder() -> cq.Workplane:
    return cq.Workplane().circle(10).extrude(15)


def hex_nut() -> cq.Workplane:
    return cq.Workplane().polygon(6, 20).extrude(8).faces(">Z").workplane().hole(10)


def ribbed() -> cq.Workplane:
    return cq.Workplane().box(40, 20, 3).union(cq.Workplane().box(3, 20, 15).translate((0, 0, 9)))


def chamfered() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).edges(">Z and |X").chamfer(2)


def revolved() -> cq.Workplane:
    return cq.Workplane("XZ").polyline([(0, 0), (10, 0), (10, 3), (6, 3), (6, 12), (0, 12)]).close().revolve(
        360, (0, 0, 0), (0, 1, 0))


def shelled() -> cq.Workplane:
    return cq.Workplane().box(20, 14, 8).faces(">Z").shell(-1.5)


def lofted(top: str) -> Callable[[], cq.Workplane]:
    def make() -> cq.Workplane:
        base = cq.Workplane().rect(10, 10).workplane(offset=8)
        return (base.circle(4) if top == "circle" else base.rect(6, 4)).loft()
    return make


def box_and_cylinder() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).union(cq.Workplane("YZ").circle(4).extrude(15))


def cross_holes() -> cq.Workplane:
    return (cq.Workplane().box(30, 20, 10).faces(">Z").workplane().pushPoints([(-7, 0), (7, 0)]).hole(5)
            .faces(">X").workplane().hole(3))


def wedge() -> cq.Workplane:
    return cq.Workplane().add(cq.Solid.makeWedge(10, 6, 8, 2, 2, 8, 4))


def sphere_cut() -> cq.Workplane:
    return cq.Workplane().box(10, 10, 10).cut(cq.Workplane().sphere(6).translate((5, 5, 5)))


def cone() -> cq.Workplane:
    return cq.Workplane().add(cq.Solid.makeCone(6, 3, 8))


def tee() -> cq.Workplane:
    return cq.Workplane().circle(5).extrude(20).union(
        cq.Workplane("XZ").circle(3).extrude(10, both=True).translate((0, 0, 10)))


def gusset() -> cq.Workplane:
    return cq.Workplane("XZ").polyline([(0, 0), (20, 0), (20, 3), (3, 3), (3, 20), (0, 20)]).close().extrude(10).union(
        cq.Workplane("XZ").polyline([(3, 3), (12, 3), (3, 12)]).close().extrude(2).translate((0, -4, 0)))


def keyed_shaft() -> cq.Workplane:
    return cq.Workplane().circle(6).extrude(30).cut(cq.Workplane().box(3, 4, 12).translate((0, 5.5, 20)))


def counterbore_grid() -> cq.Workplane:
    return cq.Workplane().box(40, 40, 6).faces(">Z").workplane().rarray(20, 20, 2, 2).cboreHole(4, 7, 2)


def drafted_rounded() -> cq.Workplane:
    return cq.Workplane().rect(10, 6).extrude(5, taper=10).edges("not(<Z or >Z)").fillet(1.0)


def cup() -> cq.Workplane:
    return cq.Workplane().circle(10).extrude(15).faces(">Z").shell(-1.5)


def spline_profile() -> cq.Workplane:
    return cq.Workplane().spline([(10, 5), (20, 0)], includeCurrent=True).lineTo(20, -8).lineTo(0, -8).close().extrude(6)


def twisted() -> cq.Workplane:
    return cq.Workplane().rect(10, 6).twistExtrude(10, 30)


def mirrored_angle() -> cq.Workplane:
    return (cq.Workplane("XZ").polyline([(0, 0), (10, 0), (10, 2), (2, 2), (2, 10), (0, 10)]).close().extrude(5)
            .mirror("YZ", union=True))


def partial_revolve() -> cq.Workplane:
    return cq.Workplane("XZ").center(8, 0).rect(4, 8).revolve(270, (-8, 0, 0), (-8, 1, 0))


def pentagon() -> cq.Workplane:
    return cq.Workplane().polygon(5, 20).extrude(6)


def slot_array() -> cq.Workplane:
    return cq.Workplane().box(50, 30, 5).faces(">Z").workplane().rarray(15, 1, 3, 1).slot2D(12, 4, 90).cutThruAll()


def boss_with_hole() -> cq.Workplane:
    return cq.Workplane().box(30, 30, 5).faces(">Z").workplane().circle(6).extrude(10).faces(">Z").workplane().hole(5)


def chamfered_corners() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).edges("|Z").chamfer(2)


def sphere_on_box() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).union(cq.Workplane().sphere(6).translate((0, 0, 5)))


def angled_hole() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).cut(cq.Workplane("YZ").circle(4).extrude(30, both=True)
                                               .rotate((0, 0, 0), (0, 0, 1), 30).translate((0, 0, 5)))


def equal_pipes() -> cq.Workplane:
    return cq.Workplane().circle(5).extrude(20).union(
        cq.Workplane("YZ").circle(5).extrude(10, both=True).translate((0, 0, 10)))


def oring_groove() -> cq.Workplane:
    return cq.Workplane().circle(10).extrude(30).cut(
        cq.Workplane("XZ").center(9, 15).rect(2, 3).revolve(360, (-9, 0, 0), (-9, 1, 0)))


def rounded_shelled() -> cq.Workplane:
    return cq.Workplane().box(30, 20, 10).edges("|Z").fillet(3).faces(">Z").shell(-1.5)


def cross_hole_shaft() -> cq.Workplane:
    return cq.Workplane().circle(8).extrude(30).cut(
        cq.Workplane("YZ").circle(2.5).extrude(20, both=True).translate((0, 0, 15)))


def bracket_with_holes() -> cq.Workplane:
    return (bracket().faces("<Z").workplane(centerOption="CenterOfBoundBox").hole(5)
            .faces("<X").workplane(centerOption="CenterOfBoundBox").hole(5))


def star() -> cq.Workplane:
    radii = [10 if k % 2 == 0 else 5 for k in range(10)]
    points = [(r * math.cos(math.pi * k / 5), r * math.sin(math.pi * k / 5)) for k, r in enumerate(radii)]
    return cq.Workplane().polyline(points).close().extrude(4)


def dimple() -> cq.Workplane:
    return cq.Workplane().box(20, 20, 10).cut(cq.Workplane().sphere(4).translate((0, 0, 7)))


def flanged_tube() -> cq.Workplane:
    return cq.Workplane().circle(15).circle(6).extrude(3).union(cq.Workplane().circle(9).circle(6).extrude(20))


def t_slot() -> cq.Workplane:
    return cq.Workplane().polyline([(-10, 0), (10, 0), (10, 10), (3, 10), (3, 7), (6, 7), (6, 3), (-6, 3), (-6, 7),
                                    (-3, 7), (-3, 10), (-10, 10)]).close().extrude(30)


def drafted_with_hole() -> cq.Workplane:
    return cq.Workplane().rect(20, 14).extrude(8, taper=5).faces(">Z").workplane().hole(5)


def chamfered_hex() -> cq.Workplane:
    return cq.Workplane().polygon(6, 20).extrude(10).faces(">Z").chamfer(1.5)


def chamfered_top() -> cq.Workplane:
    return cq.Workplane().box(20, 14, 8).faces(">Z").chamfer(1.5)


def boss_with_counterbore() -> cq.Workplane:
    return (cq.Workplane().box(40, 40, 5).faces(">Z").workplane().circle(8).extrude(10)
            .faces(">Z").workplane().cboreHole(5, 9, 4))


def bent_sheet() -> cq.Workplane:
    return cq.Workplane("XZ").polyline([(0, 0), (20, 0), (20, 2), (2, 2), (2, 15), (0, 15)]).close().extrude(10)


def knob() -> cq.Workplane:
    return (cq.Workplane().circle(10).extrude(5).faces(">Z").workplane().circle(4).extrude(10)
            .faces(">Z").workplane().polygon(6, 5).cutBlind(-6))


def square_hole_grid() -> cq.Workplane:
    return cq.Workplane().box(60, 40, 4).faces(">Z").workplane().rarray(10, 10, 5, 3).rect(4, 4).cutThruAll()


def standoff() -> cq.Workplane:
    return cq.Workplane().polygon(6, 10).extrude(12).faces(">Z").workplane().hole(3).faces("<Z").workplane().hole(3, 4)


def spoked_wheel() -> cq.Workplane:
    wheel = cq.Workplane().circle(20).circle(16).extrude(4).union(cq.Workplane().circle(5).extrude(4))
    for k in range(4):
        wheel = wheel.union(cq.Workplane().rect(34, 3).extrude(4).rotate((0, 0, 0), (0, 0, 1), 45 * k))
    return wheel


def clevis() -> cq.Workplane:
    return (cq.Workplane().box(20, 12, 16).faces(">Z").workplane().rect(20, 6).cutBlind(-10)
            .faces(">Y").workplane().center(0, 3).hole(4))


def elliptic_cam() -> cq.Workplane:
    return cq.Workplane().ellipse(10, 6).extrude(5).faces(">Z").workplane().hole(4)


def enclosure() -> cq.Workplane:
    return (cq.Workplane().box(40, 30, 20).edges("|Z").fillet(4).faces(">Z").shell(-2)
            .faces("<Z").workplane(centerOption="CenterOfBoundBox").rarray(20, 15, 2, 2).hole(3))


def slanted_slot_pocket() -> cq.Workplane:
    return cq.Workplane().box(30, 20, 10).faces(">Z").workplane().slot2D(15, 5, 30).cutBlind(-4)


def stepped_shaft() -> cq.Workplane:
    return (cq.Workplane().circle(5).extrude(10).faces(">Z").workplane().circle(3.5).extrude(8)
            .faces(">Z").workplane().circle(2).extrude(5))


def _every(w: cq.Workplane) -> cq.Workplane:
    return w.edges()


def _top(w: cq.Workplane) -> cq.Workplane:
    return w.faces(">Z").edges()


PARTS: List[Everyday] = [
    Everyday("plate with a hole, top", plate_with_hole, _top, 1.0),
    Everyday("plate with a hole, every edge", plate_with_hole, _every, 1.0),
    Everyday("rounded plate with holes, top", rounded_plate_with_holes, _top, 0.8),
    Everyday("rounded plate with holes, every edge", rounded_plate_with_holes, _every, 0.5),
    Everyday("counterbore", counterbored, lambda w: w.edges("%CIRCLE"), 0.5),
    Everyday("countersink", countersunk, lambda w: w.edges("%CIRCLE"), 0.5),
    Everyday("slotted plate, top", slotted_plate, _top, 1.0),
    Everyday("slotted plate, every edge", slotted_plate, _every, 0.8),
    Everyday("bracket, every edge", bracket, _every, 1.0),
    Everyday("round boss, every edge", round_boss, _every, 1.0),
    Everyday("tube, every edge", tube, _every, 0.5),
    Everyday("flange, every edge", flange, _every, 1.0),
    Everyday("pocket, every edge", pocketed, _every, 1.0),
    Everyday("pocket, |Z", pocketed, lambda w: w.edges("|Z"), 1.0),
    Everyday("cylinder, every edge", cylinder, _every, 2.0),
    Everyday("hex nut, top", hex_nut, _top, 0.8),
    Everyday("hex nut, every edge", hex_nut, _every, 0.5),
    Everyday("rib on a plate, every edge", ribbed, _every, 1.0),
    Everyday("chamfered block, every edge", chamfered, _every, 0.5),
    Everyday("revolved step, every edge", revolved, _every, 1.0),
    Everyday("shelled box, every edge", shelled, _every, 0.4),
    Everyday("loft square to rectangle, top", lofted("rect"), _top, 0.5),
    Everyday("loft square to circle, top", lofted("circle"), _top, 0.8),
    Everyday("loft square to circle, bottom", lofted("circle"), lambda w: w.faces("<Z").edges(), 1.0),
    Everyday("box and cylinder, every edge", box_and_cylinder, _every, 0.8),
    Everyday("crossing holes, every edge", cross_holes, _every, 0.6),
    Everyday("wedge, every edge", wedge, _every, 0.5),
    Everyday("box less a sphere, every edge", sphere_cut, _every, 0.5),
    Everyday("cone, every edge", cone, _every, 0.5),
    Everyday("tee of pipes, every edge", tee, _every, 0.5),
    Everyday("gusseted angle, every edge", gusset, _every, 0.5),
    Everyday("keyed shaft, every edge", keyed_shaft, _every, 0.4),
    Everyday("counterbore grid, every edge", counterbore_grid, _every, 0.4),
    Everyday("drafted rounded block, top", drafted_rounded, _top, 0.5),
    Everyday("cup, every edge", cup, _every, 0.5),
    Everyday("spline profile, top", spline_profile, _top, 1.0),
    Everyday("spline profile, every edge", spline_profile, _every, 0.8),
    Everyday("twisted block, top", twisted, _top, 0.5),
    Everyday("mirrored angle, every edge", mirrored_angle, _every, 0.5),
    Everyday("partial revolution, every edge", partial_revolve, _every, 0.5),
    Everyday("pentagonal prism, every edge", pentagon, _every, 1.0),
    Everyday("row of slots, every edge", slot_array, _every, 0.5),
    Everyday("boss with a hole, every edge", boss_with_hole, _every, 0.5),
    Everyday("block with chamfered corners, top", chamfered_corners, _top, 0.8),
    Everyday("sphere on a box, its foot", sphere_on_box, lambda w: w.edges("%CIRCLE"), 1.0),
    Everyday("slanted hole through a block, every edge", angled_hole, _every, 0.5),
    Everyday("O-ring groove, every edge", oring_groove, _every, 0.3),
    Everyday("rounded shelled box, every edge", rounded_shelled, _every, 0.4),
    Everyday("shaft with a cross hole, every edge", cross_hole_shaft, _every, 0.5),
    Everyday("bracket with holes, every edge", bracket_with_holes, _every, 0.8),
    Everyday("star prism, every edge", star, _every, 0.4),
    Everyday("box with a dimple, top", dimple, _top, 0.5),
    Everyday("flanged tube, every edge", flanged_tube, _every, 0.5),
    Everyday("T-slot extrusion, every edge", t_slot, _every, 0.4),
    Everyday("drafted block with a hole, every edge", drafted_with_hole, _every, 0.5),
    Everyday("chamfered hexagon, every edge", chamfered_hex, _every, 0.4),
    Everyday("box with a chamfered top, every edge", chamfered_top, _every, 0.4),
    Everyday("boss with a counterbore, every edge", boss_with_counterbore, _every, 0.5),
    Everyday("box with a chamfered top, its sides' edges", chamfered_top, lambda w: w.edges("|Z"), 0.4),
    Everyday("chamfered hexagon, its sides' edges", chamfered_hex, lambda w: w.edges("|Z"), 0.4),
    Everyday("bent sheet, every edge", bent_sheet, _every, 0.5),
    Everyday("knob with a hex socket, every edge", knob, _every, 0.3),
    Everyday("plate with a grid of square holes, top", square_hole_grid, _top, 0.4),
    Everyday("hex standoff, every edge", standoff, _every, 0.3),
    Everyday("spoked wheel, top", spoked_wheel, _top, 0.3),
    Everyday("clevis, every edge", clevis, _every, 0.5),
    Everyday("elliptic cam, every edge", elliptic_cam, _every, 0.5),
    Everyday("enclosure, every edge", enclosure, _every, 0.4),
    Everyday("slanted slot pocket, every edge", slanted_slot_pocket, _every, 0.5),
    Everyday("stepped shaft, every edge", stepped_shaft, _every, 0.4),
    Everyday("equal pipes, their joint", equal_pipes,
             lambda w: w.edges(cq.selectors.BoxSelector((-6, -6, 4), (6, 11, 16))), 1.0),
]
