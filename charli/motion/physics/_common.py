"""Checks shared by the simulations' parameters, and the copying of their states.

In: a parameter's owner (for the message), name and value. Out: the value
normalised (a float, an int, a tuple of floats) or a `CharliEvaluationError`
that names the parameter, says what it must be and what it was. Every number
is finite and at most `LARGEST` in size. States are
dataclasses of NumPy arrays and plain values; `copy_state` deep-copies one so
that a snapshot never aliases the arrays the simulation goes on mutating.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, TypeVar

import numpy as np

from ...errors import CharliEvaluationError

S = TypeVar("S")

LARGEST = 1e12
"""The largest size of a simulation's parameter (a length, a speed, a coordinate, a weight): beyond
it squares and products of a step's quantities would leave float64's range, so larger values are
refused with a message rather than left to overflow inside the step."""


def fail(owner: str, message: str) -> CharliEvaluationError:
    return CharliEvaluationError(f"{owner}: {message}")


def real(owner: str, name: str, value: Any, *, minimum: float | None = None,
         maximum: float | None = None, strict: bool = False) -> float:
    """A finite float within [minimum, maximum] (or above minimum when strict)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise fail(owner, f"`{name}` must be a number, not {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise fail(owner, f"`{name}` must be finite, not {value}")
    if abs(value) > LARGEST:
        raise fail(owner, f"`{name}` must be at most {LARGEST:g} in size, not {value:g}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        bound = f"greater than {minimum:g}" if strict else f"at least {minimum:g}"
        raise fail(owner, f"`{name}` must be {bound}, not {value:g}")
    if maximum is not None and value > maximum:
        raise fail(owner, f"`{name}` must be at most {maximum:g}, not {value:g}")
    return value


def integer(owner: str, name: str, value: Any, *, minimum: int = 0, maximum: int | None = None) -> int:
    """An int within [minimum, maximum] (a float with an integral value is accepted)."""
    if isinstance(value, bool):
        raise fail(owner, f"`{name}` must be an integer, not {value!r}")
    if isinstance(value, (float, np.floating)) and float(value).is_integer():
        value = int(value)
    if not isinstance(value, (int, np.integer)):
        raise fail(owner, f"`{name}` must be an integer, not {value!r}")
    if value < minimum:
        raise fail(owner, f"`{name}` must be at least {minimum}, not {value}")
    if maximum is not None and value > maximum:
        raise fail(owner, f"`{name}` must be at most {maximum:,}, not {value:,}")
    return int(value)


def vector(owner: str, name: str, value: Any, size: int = 3, *, nonzero: bool = False,
           minimum: float | None = None, maximum: float | None = None) -> tuple[float, ...]:
    """A tuple of `size` finite floats (optionally each within bounds, or not all zero)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise fail(owner, f"`{name}` must be {size} numbers, not {value!r}") from None
    if arr.shape != (size,):
        raise fail(owner, f"`{name}` must be {size} numbers, not {value!r}")
    if not np.all(np.isfinite(arr)):
        raise fail(owner, f"`{name}` must be finite, not {tuple(arr.tolist())}")
    if np.any(np.abs(arr) > LARGEST):
        raise fail(owner, f"each part of `{name}` must be at most {LARGEST:g} in size, not {tuple(arr.tolist())}")
    if nonzero and not np.any(arr):
        raise fail(owner, f"`{name}` must not be the zero vector")
    if minimum is not None and np.any(arr < minimum):
        raise fail(owner, f"each part of `{name}` must be at least {minimum:g}, not {tuple(arr.tolist())}")
    if maximum is not None and np.any(arr > maximum):
        raise fail(owner, f"each part of `{name}` must be at most {maximum:g}, not {tuple(arr.tolist())}")
    return tuple(float(x) for x in arr)


def points(owner: str, name: str, value: Any, *, minimum_count: int = 1) -> np.ndarray:
    """An (N, 3) array of finite floats with at least `minimum_count` rows."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise fail(owner, f"`{name}` must be a list of 3D points, not {value!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise fail(owner, f"`{name}` must be a list of 3D points (shape (N, 3)), not shape {arr.shape}")
    if len(arr) < minimum_count:
        raise fail(owner, f"`{name}` needs at least {minimum_count} points, not {len(arr)}")
    if not np.all(np.isfinite(arr)):
        raise fail(owner, f"`{name}` must hold finite numbers")
    if np.any(np.abs(arr) > LARGEST):
        raise fail(owner, f"`{name}`: each coordinate must be at most {LARGEST:g} in size, "
                          f"not {float(np.abs(arr).max()):g}")
    return arr


def choice(owner: str, name: str, value: Any, options: tuple[str, ...]) -> str:
    if value not in options:
        listed = ", ".join(f'"{o}"' for o in options)
        raise fail(owner, f"`{name}` must be one of {listed}, not {value!r}")
    return value


def time_step(owner: str, dt: Any) -> float:
    """A step length: a finite number greater than 0."""
    return real(owner, "dt", dt, minimum=0.0, strict=True)


def copy_state(state: S) -> S:
    """A deep copy of a state dataclass: arrays copied, nested dicts (a generator's state) too."""
    values = {}
    for f in dataclasses.fields(state):
        v = getattr(state, f.name)
        values[f.name] = v.copy() if isinstance(v, np.ndarray) else copy.deepcopy(v)
    return type(state)(**values)


def check_state(owner: str, state: Any, expected: Any) -> None:
    """Refuse a snapshot of another kind, or whose arrays do not fit this simulation's shapes."""
    if type(state) is not type(expected):
        raise fail(owner, f"set_state needs a {type(expected).__name__}, not {type(state).__name__}")
    for f in dataclasses.fields(expected):
        mine, theirs = getattr(expected, f.name), getattr(state, f.name)
        if isinstance(mine, np.ndarray):
            if not isinstance(theirs, np.ndarray) or theirs.shape != mine.shape:
                shape = getattr(theirs, "shape", None)
                raise fail(owner, f"set_state: `{f.name}` must have shape {mine.shape}, not {shape}")


def orthonormal_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u, v, w): w the unit axis, u and v unit and perpendicular to it, u × v = w."""
    w = np.asarray(axis, dtype=float)
    w = w / np.linalg.norm(w)
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(helper, w)
    u /= np.linalg.norm(u)
    return u, np.cross(w, u), w
