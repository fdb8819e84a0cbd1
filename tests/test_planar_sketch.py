"""to_sketch: CadQuery and build123d sketches of a solution."""

from __future__ import annotations

import math
import sys

import pytest

from cq_vrfillet.planar import Cycle, PlanarInputError, Ray, apollonius, merge_translational, to_sketch


@pytest.fixture
def example3():
    shared = Ray(0.0, 1.0, 0.0)
    cluster1 = [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 18.0)]
    cluster2 = [Cycle(0.0, 22.0, 10.0), Cycle(35.0, 30.0, 18.0)]
    return shared, cluster1, cluster2, merge_translational(shared, cluster1, cluster2)


def test_planar_core_does_not_import_occt() -> None:
    """With OCP and cadquery made unimportable, the planar solver (and the numeric core)
    still imports and solves; importing the package merely skips the OCCT front ends."""
    import subprocess

    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('OCP', 'cadquery', 'build123d'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import cq_vrfillet.planar as p\n"
        "from cq_vrfillet.planar import Cycle, Ray\n"
        "r = p.merge_translational(Ray(0.0, 1.0, 0.0), [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 18.0)],"
        " [Cycle(0.0, 22.0, 10.0), Cycle(35.0, 30.0, 18.0)])\n"
        "print(len(r.solutions) > 0, 'OCP' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True False"


def test_cadquery_sketch(example3) -> None:
    shared, cluster1, cluster2, result = example3
    sol = result.solutions[0]
    sketch = to_sketch(sol, shared, cluster1, cluster2)
    edges = sketch._edges
    assert len(edges) == 6  # shared line, four cycles, the solution
    circle = sketch._tags["solution"][0]
    assert circle.radius() == pytest.approx(abs(sol.radius))
    center = circle.arcCenter()
    assert (center.x, center.y) == pytest.approx(sol.center)
    # cluster 2 is drawn translated by d
    radii_centres = sorted((round(e.arcCenter().x, 6), round(e.radius(), 6)) for e in edges if e.geomType() == "CIRCLE")
    assert (round(35.0 + sol.d, 6), 18.0) in radii_centres


def test_build123d_sketch(example3) -> None:
    shared, cluster1, cluster2, result = example3
    sketch = to_sketch(result.solutions[-1], shared, cluster1, cluster2, kind="build123d")
    assert len(sketch.edges()) == 6
    circles = [e for e in sketch.edges() if e.geom_type.name == "CIRCLE"]
    assert len(circles) == 5
    assert abs(result.solutions[-1].radius) == pytest.approx(max(c.radius for c in circles) if abs(result.solutions[-1].radius) >= 18 else abs(result.solutions[-1].radius))


def test_apollonius_sketch_and_bad_kind() -> None:
    rays = [Ray.through_points((0, 0), (4, 0)), Ray.through_points((4, 0), (0, 3)), Ray.through_points((0, 3), (0, 0))]
    sol = apollonius(*rays).solutions[0]
    sketch = to_sketch(sol, None, rays)
    circles = [e for e in sketch._edges if e.geomType() == "CIRCLE"]
    assert len(circles) == 1 and circles[0].radius() == pytest.approx(abs(sol.radius))
    assert math.isclose(len(sketch._edges), 4)
    with pytest.raises(PlanarInputError, match="kind"):
        to_sketch(sol, None, rays, kind="freecad")
