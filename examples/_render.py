"""Shaded pictures of solids with matplotlib (Agg), shared by the examples.

Each face is tessellated (``cq.Face.tessellate``, triangles wound to the face's outward
normal), triangles facing away from the camera are culled (the part is a closed
solid, so they are hidden anyway and culling spares matplotlib's painter's sort most
of its mistakes), and the rest are shaded by Lambert's law from a key light and a
weaker light at the camera, plus an ambient term.  Blend faces made by cq_vrfillet (:func:`cq_vrfillet.check.blend_faces`)
are drawn orange, every other face grey.

    from _render import render
    render(part.val(), "out/part.png", "my part", view=(25, -60))

A picture of a few thousand triangles takes well under a second or two.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, List, Optional, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

import cadquery as cq  # noqa: E402

from cq_vrfillet.check import blend_faces  # noqa: E402

BLEND_RGB = np.array([0.95, 0.55, 0.15])
BASE_RGB = np.array([0.72, 0.74, 0.78])
AMBIENT, KEY, HEADLIGHT = 0.22, 0.58, 0.22  # light shares: ambient, key light, light from the camera


def _as_shape(shape) -> cq.Shape:
    if isinstance(shape, cq.Workplane):
        return shape.val()
    if isinstance(shape, cq.Shape):
        return shape
    if hasattr(shape, "wrapped"):  # build123d
        return cq.Shape.cast(shape.wrapped)
    return cq.Shape.cast(shape)  # TopoDS_Shape


def _view_vector(elev: float, azim: float) -> np.ndarray:
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def triangles(shape, tol: Optional[float] = None, angular_tol: float = 0.1,
              highlight: Optional[Iterable[int]] = None) -> List[Tuple[np.ndarray, bool]]:
    """Per face: its triangles, shape (n, 3, 3), and whether it is highlighted (default:
    whether it is one of our blend faces)."""
    solid = _as_shape(shape)
    if tol is None:
        bb = solid.BoundingBox()
        tol = max(bb.DiagonalLength / 1000.0, 1e-3)
    blends = set(blend_faces(solid) if highlight is None else highlight)
    out = []
    for index, face in enumerate(solid.Faces()):
        vertices, tris = face.tessellate(tol, angular_tol)
        if not tris:
            continue
        xyz = np.array([v.toTuple() for v in vertices])
        out.append((xyz[np.array(tris)], index in blends))
    return out


def draw(ax, shape, title: str = "", view: Tuple[float, float] = (25.0, -60.0),
         light: Optional[Sequence[float]] = None, tol: Optional[float] = None,
         lines: Iterable[np.ndarray] = (), line_color: str = "crimson", zoom: float = 1.25,
         highlight: Optional[Iterable[int]] = None) -> None:
    """Draw ``shape`` shaded into a 3-D axes ``ax`` (from ``fig.add_subplot(projection="3d")``).

    Args:
        view: (elevation, azimuth) of the camera, degrees.
        light: direction towards the key light (need not be unit); default: above the
            camera and to its left, so every face the camera sees is lit.
        tol: linear tessellation tolerance, model units (default: bounding diagonal / 1000).
        lines: polylines, each shape (n, 3), drawn on top (a spine, say).
        highlight: indices in ``shape.Faces()`` to colour orange instead of our blend faces
            (to show another system's fillet faces).
    """
    elev, azim = view
    eye = _view_vector(elev, azim)
    if light is None:
        left = np.cross((0.0, 0.0, 1.0), eye)
        left = left / max(np.linalg.norm(left), 1e-12)
        light = eye + 0.7 * np.array([0.0, 0.0, 1.0]) - 0.4 * left
    key = np.asarray(light, dtype=float)
    key = key / np.linalg.norm(key)
    polys, colours = [], []
    for tris, is_blend in triangles(shape, tol, highlight=highlight):
        normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        length = np.linalg.norm(normals, axis=1)
        keep = length > 0
        tris, normals = tris[keep], normals[keep] / length[keep, None]
        front = normals @ eye > -1e-3
        tris, normals = tris[front], normals[front]
        shade = (AMBIENT + KEY * np.clip(normals @ key, 0.0, 1.0)
                 + HEADLIGHT * np.clip(normals @ eye, 0.0, 1.0))
        base = BLEND_RGB if is_blend else BASE_RGB
        polys.append(tris)
        colours.append(np.clip(shade[:, None] * base[None, :], 0, 1))
    polys_all = np.concatenate(polys) if polys else np.zeros((0, 3, 3))
    colour_all = np.concatenate(colours) if colours else np.zeros((0, 3))
    collection = Poly3DCollection(polys_all, facecolors=colour_all, edgecolors=colour_all, linewidths=0.4,
                                  antialiased=False)
    ax.add_collection3d(collection)
    for line in lines:
        line = np.asarray(line)
        ax.add_collection3d(Line3DCollection([line], colors=line_color, linewidths=1.4))
    bb = _as_shape(shape).BoundingBox()
    lo, hi = np.array([bb.xmin, bb.ymin, bb.zmin]), np.array([bb.xmax, bb.ymax, bb.zmax])
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9 + 0.02 * (hi - lo).max()), zoom=zoom)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)


def render(shape, path, title: str = "", view: Tuple[float, float] = (25.0, -60.0),
           size: Tuple[float, float] = (6.0, 5.0), dpi: int = 110, **options) -> Path:
    """One shaded picture of ``shape`` written to ``path`` (PNG)."""
    fig = plt.figure(figsize=size)
    ax = fig.add_subplot(projection="3d")
    draw(ax, shape, title, view, **options)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def render_panels(panels: Sequence[dict], path, columns: int = 3, suptitle: str = "",
                  panel_size: Tuple[float, float] = (3.6, 3.2), dpi: int = 100) -> Path:
    """Several shaded pictures side by side; each panel a dict of :func:`draw`'s keywords
    (``shape`` required)."""
    rows = -(-len(panels) // columns)
    height = panel_size[1] * rows + (0.5 if suptitle else 0.1)
    fig = plt.figure(figsize=(panel_size[0] * columns, height))
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(rows, columns, k + 1, projection="3d")
        panel = dict(panel)
        draw(ax, panel.pop("shape"), **panel)
    if suptitle:
        fig.suptitle(suptitle, fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=1 - (0.75 if suptitle else 0.35) / height,
                        wspace=0.02, hspace=0.15)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
