"""The base classes of the scene data types, and their parameter signatures.

A type is one class (a subclass of `Primitive`, `Transform`, `Attribute` or
`Operation`) and one registration on a `Registry`; a builtin function is a
`Builtin` and a cast a `Conversion`, each a value registered the same way. Its `params` declare the
names, kinds, defaults and ranges of its arguments, so the resolver catches a
wrong number or kind of arguments at load time with the position; its
docstring is its user documentation.

Argument values reaching a type are evaluated: floats, `(x, y, z)` tuples of
floats, strings, or `ModelValue`s for parameters of kind "model".
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

from . import polygons

REQUIRED: Any = object()
"""Marks a parameter with no default."""

KINDS = ("number", "point", "string", "model")


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter of a type: its name, kind, default and allowed range.

    `variadic` marks the last parameter of a signature that takes any number of
    arguments from `minimum` on (the points of a `polygon`). `choices` lists the
    strings a "string" parameter accepts. `unit` names what a number measures
    ("degrees", "scene units", "seconds"...), for the language reference.
    """

    name: str
    kind: str = "number"
    default: Any = REQUIRED
    low: float | None = None
    high: float | None = None
    variadic: bool = False
    minimum: int = 0
    choices: tuple[str, ...] | None = None
    unit: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED and not self.variadic


def arity(params: tuple[Param, ...]) -> tuple[int, int | None]:
    """(fewest, most) arguments a signature accepts; most is None when variadic."""
    fewest = sum(1 for p in params if p.required)
    if params and params[-1].variadic:
        return fewest + params[-1].minimum, None
    return fewest, len(params)


class Geometry:
    """The built internal representation of a primitive, in local coordinates.

    vertices: (N, 3) float64 (read-only once built: geometry is shared between
    records and frames). A surface primitive has faces, a line primitive has
    lines (polylines as vertex-index tuples, each of 2 or more).

    **Faces are polygons** of any size >= 3, kept as they were made (a cube's
    six squares, a grid's quads, an OBJ file's n-gons), counter-clockwise seen
    from the front. Two views of them, both read-only and 0-based:

    - `faces`: a tuple of vertex-index tuples, one a face (the kernel API's
      form, DESIGN.md §3: `record.faces`);
    - `face_offsets` (F + 1,) and `face_indices` (K,): the same faces packed,
      face f being face_indices[face_offsets[f]:face_offsets[f + 1]]
      (`charli.types.polygons`), for code that works on whole arrays.

    Either is made from the other on first use, so a mesh built from arrays
    (`from_polygons`, `from_triangles`) never makes a tuple per face unless
    someone asks for `.faces`. `triangles` is the faces split into triangles
    for the consumers that need them (renderers, glTF, picking): the one
    place a polygon is triangulated (`polygons.triangulate`).

    colours: None, or (N, 4) floats from 0 to 1, a colour (sRGB, as in a
    script) and opacity per vertex, as a mesh file gave them; exporters write
    them (glTF COLOR_0, USD displayColor).
    """

    __slots__ = ("vertices", "_faces", "lines", "_offsets", "_indices", "_triangles", "_triangle_faces",
                 "colours")

    def __init__(self, vertices: np.ndarray, faces: tuple = (), lines: tuple = ()) -> None:
        self.vertices = vertices
        self._faces = faces
        self.lines = lines
        self._offsets = self._indices = self._triangles = self._triangle_faces = None
        self.colours = None

    @classmethod
    def from_polygons(cls, vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> "Geometry":
        """A surface of packed polygon faces (see the class docstring); the arrays are kept read-only."""
        g = cls(vertices)
        g._faces = None
        g._offsets = polygons.frozen_ints(offsets)
        g._indices = polygons.frozen_ints(indices)
        return g

    @classmethod
    def from_triangles(cls, vertices: np.ndarray, triangles: np.ndarray) -> "Geometry":
        """A surface whose faces are the rows of an (M, 3) triangle array."""
        tris = np.ascontiguousarray(triangles, dtype=np.int64).reshape(-1, 3)
        tris.setflags(write=False)
        g = cls.from_polygons(vertices, np.arange(len(tris) + 1) * 3, tris.reshape(-1))
        g._triangles = tris
        g._triangle_faces = None
        return g

    @property
    def faces(self) -> tuple:
        if self._faces is None:
            self._faces = polygons.unpack(self.face_offsets, self.face_indices)
        return self._faces

    @property
    def face_offsets(self) -> np.ndarray:
        """(F + 1,) int64: where each face starts in `face_indices` (and where the last ends)."""
        if self._offsets is None:
            self._offsets, self._indices = polygons.pack(self._faces)
        return self._offsets

    @property
    def face_indices(self) -> np.ndarray:
        """(K,) int64: the vertex indices of every face, one face after another."""
        if self._indices is None:
            self._offsets, self._indices = polygons.pack(self._faces)
        return self._indices

    @property
    def triangles(self) -> np.ndarray:
        """(M, 3) int array: the faces split into triangles, in face order, computed once."""
        if self._triangles is None:
            tris, owner = polygons.triangulate(self.vertices, self.face_offsets, self.face_indices)
            tris = np.ascontiguousarray(tris, dtype=np.int64).reshape(-1, 3)
            tris.setflags(write=False)
            self._triangles, self._triangle_faces = tris, owner
        return self._triangles

    @property
    def triangle_faces(self) -> np.ndarray:
        """(M,) int array: the face each of `triangles` comes from."""
        if self._triangle_faces is None:
            tris = self.triangles
            if self._triangle_faces is None:
                offsets = self.face_offsets
                if len(tris) == len(offsets) - 1:  # every face a triangle
                    self._triangle_faces = np.arange(len(tris))
                else:
                    self._triangle_faces = polygons.triangulate(self.vertices, offsets, self.face_indices)[1]
        return self._triangle_faces

    @property
    def face_count(self) -> int:
        return len(self._faces) if self._faces is not None else len(self.face_offsets) - 1

    def __repr__(self) -> str:
        return f"<Geometry {len(self.vertices)} vertices, {self.face_count} faces, {len(self.lines)} lines>"


class SceneType(ABC):
    """What every registered type has: a name, aliases, a signature and a category.

    The language reference (`charli doc`) is made from these: the docstring's
    first line is the one-sentence summary and the rest its description;
    `thesis` names the thesis section the type comes from ("§3.3"), and
    `example` is a short script using it, run by the tests.
    """

    category: ClassVar[str] = ""
    name: ClassVar[str] = ""
    aliases: ClassVar[tuple[str, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    thesis: ClassVar[str] = ""
    example: ClassVar[str] = ""

    @classmethod
    def doc(cls) -> str:
        return (cls.__doc__ or "").strip()

    def __repr__(self) -> str:
        return f"<{self.category} {self.name}>"


class Transform(SceneType):
    """A transform: its arguments give a 4x4 matrix (column vectors, `M @ p`)."""

    category = "transform"

    @abstractmethod
    def matrix(self, args: tuple) -> np.ndarray:
        """The 4x4 float64 matrix for evaluated arguments."""


class Attribute(SceneType):
    """An attribute: its arguments give the value of one attribute slot (`key`)."""

    category = "attribute"
    key: ClassVar[str] = ""

    @abstractmethod
    def value(self, args: tuple) -> Any:
        """The slot's value for evaluated arguments (e.g. an (r, g, b) tuple)."""


class Primitive(SceneType):
    """A primitive: its arguments and the kernel settings give its `Geometry`.

    `role` is "surface", "line", "camera" or "light". A *volatile* primitive's
    shape depends on more than its arguments, so it is rebuilt on every update.
    """

    category = "primitive"
    role: ClassVar[str] = "surface"
    volatile: ClassVar[bool] = False

    @abstractmethod
    def build(self, args: tuple, settings: "BuildSettings") -> Geometry | None:
        """The geometry for evaluated arguments (None for cameras and lights)."""


class Operation(SceneType):
    """A modelling operation applied to a primitive of type `applies_to`.

    Operations written after a primitive or cast apply in order to one working
    state (`charli.types.operations.MeshState` for meshes): some set the state
    (`select`, `range`, `decay`), others change the shape (`pull`, `twist`).
    """

    category = "operation"
    applies_to: ClassVar[str] = "mesh"

    @abstractmethod
    def apply(self, state: Any, args: tuple) -> None:
        """Apply the operation with evaluated arguments to the working state, in place."""


@dataclass(frozen=True, slots=True)
class BuildSettings:
    """Kernel settings a primitive's build may read.

    resolution: segments around a sphere, cylinder, cone or torus (and half as
    many rings on a sphere); base_dir: the folder that relative file names in a
    script are read from; assets: where files are read and parsed meshes kept
    (`charli.types.assets.Assets`, one per kernel; None reads from disk).
    """

    resolution: int = 24
    base_dir: str = "."
    assets: Any = None  # charli.types.assets.Assets: the kernel's files (mesh files read through it)


@dataclass(frozen=True, slots=True)
class Builtin:
    """A function callable in expressions: `name(args)` evaluates `fn(*args)`.

    `fn` takes and returns floats; it raises `CharliEvaluationError` (without a
    position: the kernel adds it) for arguments outside its domain. `doc`
    (whose first line is `name(args): what it gives`), `example` (a script)
    and `thesis` (a section) make its entry in the language reference.
    """

    name: str
    fn: Callable[..., float]
    min_args: int
    max_args: int
    doc: str = ""
    lazy: bool = False  # evaluates only the arguments it needs: fn gets the first value, then thunks
    example: str = ""
    thesis: str = ""


@dataclass(frozen=True, slots=True)
class Conversion:
    """A cast from one primitive type to another, with a cost for chain search.

    `follow`, when given, is the same conversion working following change:
    `follow(pieces, settings, state) -> (result, state)`, where `state` is
    what it returned the last time the same cast ran (None the first time);
    it must return what `convert(pieces, settings)` would. `doc` (else the
    docstring of `convert`), `example` and `thesis` make its entry in the
    language reference.
    """

    source: str
    target: str
    convert: Callable[..., Any]
    cost: float = 1.0
    follow: Callable[..., Any] | None = None
    doc: str = ""
    example: str = ""
    thesis: str = ""
