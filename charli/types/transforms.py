"""The shipped transforms: evaluated arguments in, a 4x4 matrix out.

In: a transform's evaluated arguments (floats and `(x, y, z)` tuples, with
defaults already filled in by the kernel). Out: a fresh 4x4 float64 array in
the column-vector convention (`M @ [x, y, z, 1]`).

Coordinates (DESIGN.md §2): right-handed, Y up, angles in degrees, a positive
rotation turns counter-clockwise seen looking down the axis towards the
origin (the right-hand rule). Transforms written after a statement apply in
the order written, so `scale(...) rotatez(...) translatex(...)` is `T·R·S`;
composing is the kernel's business, these classes give one factor each.

`matrix()` is on the hot path (about 10^5 calls a frame), so each builds its
array with as few NumPy calls as possible, from Python floats computed with
`math`: sparse matrices copy a read-only identity and store their few entries,
dense ones (`rotate`, `lookat`) reshape one flat list — the fastest ways, as
`bench/transforms.py` measures.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliEvaluationError
from .base import Param, Transform

_IDENTITY = np.eye(4)
_IDENTITY.flags.writeable = False  # copied, never handed out
_array = np.array
_radians, _cos, _sin, _sqrt, _isfinite = math.radians, math.cos, math.sin, math.sqrt, math.isfinite

# cos and sin of whole quarter turns, exactly: a `rotatey(90)` then maps the
# axes onto each other without 6e-17 residues, so the corners of a model built
# from quarter-turned pieces coincide exactly and a cast can weld them.
_QUARTERS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


def cos_sin(deg: float) -> tuple[float, float]:
    """(cos, sin) of an angle in degrees, exact for multiples of 90. The rotations write `0.0 - s`
    where the matrix holds minus the sine, so that a turn by 0 is the identity to the bit (no -0.0):
    the kernel passes over an identity in a statement's product (`rotatey(time * 0)` in a field)."""
    try:
        q, rest = divmod(deg, 90.0)
        if rest == 0.0:
            return _QUARTERS[int(q) & 3]
        a = _radians(deg)
        return _cos(a), _sin(a)
    except (ValueError, OverflowError):  # inf or nan: math refuses
        raise CharliEvaluationError(f"an angle must be a finite number, not {deg!r}") from None


def _unit(x: float, y: float, z: float, zero: str) -> tuple[float, float, float]:
    """(x, y, z) made a unit vector, scaled first so that squaring neither overflows nor underflows
    (an axis of <1e200, 0, 0> or <1e-200, 0, 0> is the X axis); the zero vector is an error."""
    m = max(abs(x), abs(y), abs(z))
    if not m > 0.0:  # also refuses nan
        raise CharliEvaluationError(zero)
    x, y, z = x / m, y / m, z / m
    n = _sqrt(x * x + y * y + z * z)
    return x / n, y / n, z / n


class Translate(Transform):
    """Move by an offset.

    translate(x, y, z): x, y, z are the offset along each axis, in scene units.
    """

    name = "translate"
    thesis = "§3.3"
    example = "cube(1) translate(-0.65, 2, 0);"
    params = (Param("x", unit="scene units"), Param("y", unit="scene units"), Param("z", unit="scene units"))

    def matrix(self, args: tuple) -> np.ndarray:
        x, y, z = args
        m = _IDENTITY.copy()
        m[0, 3] = x
        m[1, 3] = y
        m[2, 3] = z
        return m


class TranslateX(Transform):
    """Move along the X axis.

    translatex(d): d is the distance, in scene units (negative moves towards −X).
    """

    name = "translatex"
    thesis = "§3.3"
    example = "cube(1) translatex(1);"
    params = (Param("d", unit="scene units"),)

    def matrix(self, args: tuple) -> np.ndarray:
        m = _IDENTITY.copy()
        m[0, 3] = args[0]
        return m


class TranslateY(Transform):
    """Move along the Y (up) axis.

    translatey(d): d is the distance, in scene units (negative moves down).
    """

    name = "translatey"
    thesis = "§3.3"
    example = "cube(1) translatey(-0.5);"
    params = (Param("d", unit="scene units"),)

    def matrix(self, args: tuple) -> np.ndarray:
        m = _IDENTITY.copy()
        m[1, 3] = args[0]
        return m


class TranslateZ(Transform):
    """Move along the Z axis (towards a default camera, which looks down −Z).

    translatez(d): d is the distance, in scene units.
    """

    name = "translatez"
    thesis = "§3.3"
    example = "cube(1) translatez(2);"
    params = (Param("d", unit="scene units"),)

    def matrix(self, args: tuple) -> np.ndarray:
        m = _IDENTITY.copy()
        m[2, 3] = args[0]
        return m


class RotateX(Transform):
    """Rotate about the X axis.

    rotatex(deg): the angle in degrees; positive turns counter-clockwise seen
    from +X looking towards the origin, so rotatex(90) takes +Y to +Z.
    """

    name = "rotatex"
    thesis = "§3.3"
    example = """\
rotatex(45);
cube(1);
"""
    params = (Param("deg", unit="degrees"),)

    def matrix(self, args: tuple) -> np.ndarray:
        c, s = cos_sin(args[0])
        m = _IDENTITY.copy()
        m[1, 1] = c
        m[1, 2] = 0.0 - s
        m[2, 1] = s
        m[2, 2] = c
        return m


class RotateY(Transform):
    """Rotate about the Y (up) axis.

    rotatey(deg): the angle in degrees; positive turns counter-clockwise seen
    from above (+Y looking down), so rotatey(90) takes +Z to +X.
    """

    name = "rotatey"
    thesis = "§3.3"
    example = "cube(1) rotatey({ 0 at 0 sec linear 360 at 4 sec });"
    params = (Param("deg", unit="degrees"),)

    def matrix(self, args: tuple) -> np.ndarray:
        c, s = cos_sin(args[0])
        m = _IDENTITY.copy()
        m[0, 0] = c
        m[0, 2] = s
        m[2, 0] = 0.0 - s
        m[2, 2] = c
        return m


class RotateZ(Transform):
    """Rotate about the Z axis.

    rotatez(deg): the angle in degrees; positive turns counter-clockwise seen
    from +Z looking towards the origin, so rotatez(90) takes +X to +Y.
    """

    name = "rotatez"
    thesis = "§3.3"
    example = "cube(1) scale(0.5, 2, 0.5) rotatez(30);"
    params = (Param("deg", unit="degrees"),)

    def matrix(self, args: tuple) -> np.ndarray:
        c, s = cos_sin(args[0])
        m = _IDENTITY.copy()
        m[0, 0] = c
        m[0, 1] = 0.0 - s
        m[1, 0] = s
        m[1, 1] = c
        return m


class Rotate(Transform):
    """Rotate about an axis through the origin.

    rotate(deg, <axis>): deg is the angle in degrees, counter-clockwise seen
    looking down the axis towards the origin (right-hand rule); <axis> is the
    axis direction, of any non-zero length. rotate(a, <0,0,1>) is rotatez(a).
    A zero axis is an error.
    """

    name = "rotate"
    example = "cube(1) rotate(45, <1, 1, 0>);"
    params = (Param("deg", unit="degrees"), Param("axis", "point"))

    def matrix(self, args: tuple) -> np.ndarray:
        deg, (x, y, z) = args
        x, y, z = _unit(x, y, z, "rotate needs a non-zero axis")
        c, s = cos_sin(deg)
        t = 1.0 - c
        # Rodrigues' formula: c·I + s·[axis]x + t·axis·axisᵀ
        return _array([t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0,
                       t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0,
                       t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0,
                       0.0, 0.0, 0.0, 1.0]).reshape(4, 4)


class Scale(Transform):
    """Scale along each axis, about the origin.

    scale(x, y, z): the factor along X, Y and Z (1 leaves that axis alone, a
    negative factor mirrors it, 0 flattens it).
    """

    name = "scale"
    thesis = "§3.3"
    example = "cube(1) scale(1, 2, 0.5);"
    params = (Param("x", unit="factor"), Param("y", unit="factor"), Param("z", unit="factor"))

    def matrix(self, args: tuple) -> np.ndarray:
        x, y, z = args
        m = _IDENTITY.copy()
        m[0, 0] = x
        m[1, 1] = y
        m[2, 2] = z
        return m


class ScaleXYZ(Transform):
    """Scale uniformly about the origin.

    scalexyz(s): the factor on all three axes (scalexyz(2) doubles the size).
    """

    name = "scalexyz"
    thesis = "§3.3"
    example = "sphere(1) scalexyz(0.7);"
    params = (Param("s", unit="factor"),)

    def matrix(self, args: tuple) -> np.ndarray:
        s = args[0]
        m = _IDENTITY.copy()
        m[0, 0] = s
        m[1, 1] = s
        m[2, 2] = s
        return m


class LookAt(Transform):
    """Place an object at an eye point, turned to face a target point.

    lookat(<eye>, <target>): the object's local origin goes to <eye> and its
    local −Z axis points at <target>, with its local +Y as close to world +Y
    as possible; so a camera (which looks down its local −Z with +Y up) sees
    the target in the middle of its view, upright. The result is rigid: a
    rotation and a translation, no scaling. Looking straight down, the local
    +Y points to world −Z; straight up, to world +Z (local +X stays world +X
    in both). The eye and the target must differ.
    """

    name = "lookat"
    example = """\
camera(45) lookat(<3, 3, 6>, <0, 0, 0>);
cube(1);
"""
    params = (Param("eye", "point", unit="scene units"), Param("target", "point", unit="scene units"))

    def matrix(self, args: tuple) -> np.ndarray:
        return look_at(*args)


def look_at(eye, target, up=None) -> np.ndarray:
    """The matrix of a frame at `eye` whose local −Z looks at `target` and whose local +Y leans
    towards `up` (world +Y when not given): the `lookat` transform, and the renderers' cameras.

    Looking along `up`, local +X is kept along world +X when that is perpendicular (the straight
    up or down `lookat`), else any perpendicular. With world +Y the arithmetic is written out (the
    transform is on the hot path)."""
    (ex, ey, ez), (tx, ty, tz) = eye, target
    ex, ey, ez = float(ex), float(ey), float(ez)
    # local +Z points from the target back to the eye
    zx, zy, zz = ex - tx, ey - ty, ez - tz
    if not _isfinite(zx + zy + zz):
        raise CharliEvaluationError("lookat: the eye and the target are too far apart to tell the "
                                    "direction between them")
    zx, zy, zz = _unit(zx, zy, zz, "lookat needs an eye point different from its target")
    if up is None or (up[0] == 0.0 and up[2] == 0.0 and up[1] > 0.0):
        # local +X = world up × local +Z, normalised
        h = _sqrt(zx * zx + zz * zz)
        if h > 1e-12:
            rx, rz = zz / h, -zx / h
        else:  # looking straight up or down: keep +X
            rx, rz = 1.0, 0.0
        # local +Y = local +Z × local +X (rx, 0, rz)
        ux, uy, uz = zy * rz, zz * rx - zx * rz, -zy * rx
        return _array([rx, ux, zx, ex,
                       0.0, uy, zy, ey,
                       rz, uz, zz, ez,
                       0.0, 0.0, 0.0, 1.0]).reshape(4, 4)
    vx, vy, vz = _unit(float(up[0]), float(up[1]), float(up[2]), "lookat needs an up direction")
    rx, ry, rz = vy * zz - vz * zy, vz * zx - vx * zz, vx * zy - vy * zx   # up × local +Z
    n = _sqrt(rx * rx + ry * ry + rz * rz)
    if n < 1e-9:   # looking along up: world +X where it is perpendicular, else local +Z × world +Y
        rx, ry, rz = (1.0, 0.0, 0.0) if abs(zx) < 1e-12 else (-zz, 0.0, zx)
        n = _sqrt(rx * rx + ry * ry + rz * rz)
    rx, ry, rz = rx / n, ry / n, rz / n
    ux, uy, uz = zy * rz - zz * ry, zz * rx - zx * rz, zx * ry - zy * rx   # local +Z × local +X
    return _array([rx, ux, zx, ex,
                   ry, uy, zy, ey,
                   rz, uz, zz, ez,
                   0.0, 0.0, 0.0, 1.0]).reshape(4, 4)


SHIPPED: tuple[type[Transform], ...] = (
    Translate, TranslateX, TranslateY, TranslateZ,
    RotateX, RotateY, RotateZ, Rotate,
    Scale, ScaleXYZ, LookAt,
)
