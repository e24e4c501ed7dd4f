"""Building a transform's 4x4 matrix: the ways of filling an array, and the shipped transforms, per call.

`Transform.matrix()` runs about 10^5 times a frame, so charli/types/transforms.py builds each
array in the way measured fastest here: sparse matrices (an axis rotation, a translation) copy a
read-only identity and store their few entries, dense ones (`rotate`, `lookat`) reshape one flat
list. Printed: the median of --runs timeit repeats, in µs per call, and each way's ratio to the
fastest of its group.

    python bench/transforms.py [--runs 7] [--number 100000]
"""

from __future__ import annotations

import argparse
import math
import statistics
import timeit

import numpy as np

from charli.types.transforms import SHIPPED as SHIPPED_TRANSFORMS

IDENTITY = np.eye(4)
IDENTITY.flags.writeable = False
C, S = math.cos(0.5), math.sin(0.5)
D = [C, 0.0, S, 1.0, 0.0, 1.0, 0.0, 2.0, -S, 0.0, C, 3.0, 0.0, 0.0, 0.0, 1.0]


def eye_copy_sparse():
    m = IDENTITY.copy()
    m[0, 0] = C; m[0, 2] = S; m[2, 0] = -S; m[2, 2] = C  # noqa: E702
    return m


def zeros_sparse():
    m = np.zeros((4, 4))
    m[0, 0] = C; m[0, 2] = S; m[1, 1] = 1.0; m[2, 0] = -S; m[2, 2] = C; m[3, 3] = 1.0  # noqa: E702
    return m


def flat_sparse():
    return np.array([C, 0.0, S, 0.0, 0.0, 1.0, 0.0, 0.0, -S, 0.0, C, 0.0, 0.0, 0.0, 0.0, 1.0]).reshape(4, 4)


def nested_sparse():
    return np.array([[C, 0.0, S, 0.0], [0.0, 1.0, 0.0, 0.0], [-S, 0.0, C, 0.0], [0.0, 0.0, 0.0, 1.0]])


def eye_sparse():
    m = np.eye(4)
    m[0, 0] = C; m[0, 2] = S; m[2, 0] = -S; m[2, 2] = C  # noqa: E702
    return m


def eye_copy_translation():
    m = IDENTITY.copy()
    m[0, 3] = 1.0; m[1, 3] = 2.0; m[2, 3] = 3.0  # noqa: E702
    return m


def eye_copy_column():
    m = IDENTITY.copy()
    m[:3, 3] = (1.0, 2.0, 3.0)
    return m


def flat_translation():
    return np.array([1.0, 0, 0, 1.0, 0, 1.0, 0, 2.0, 0, 0, 1.0, 3.0, 0, 0, 0, 1.0]).reshape(4, 4)


def nested_translation():
    return np.array([[1.0, 0, 0, 1.0], [0, 1.0, 0, 2.0], [0, 0, 1.0, 3.0], [0, 0, 0, 1.0]])


def flat_dense():
    return np.array(D).reshape(4, 4)


def eye_copy_dense():
    m = IDENTITY.copy()
    m[0, 0] = D[0]; m[0, 1] = D[1]; m[0, 2] = D[2]; m[0, 3] = D[3]  # noqa: E702
    m[1, 0] = D[4]; m[1, 1] = D[5]; m[1, 2] = D[6]; m[1, 3] = D[7]  # noqa: E702
    m[2, 0] = D[8]; m[2, 1] = D[9]; m[2, 2] = D[10]; m[2, 3] = D[11]  # noqa: E702
    return m


def nested_tuples_dense():
    return np.array((tuple(D[0:4]), tuple(D[4:8]), tuple(D[8:12]), (0.0, 0.0, 0.0, 1.0)))


GROUPS = {
    "sparse (one axis rotation)": [eye_copy_sparse, zeros_sparse, flat_sparse, nested_sparse, eye_sparse],
    "translation": [eye_copy_translation, eye_copy_column, flat_translation, nested_translation],
    "dense (12 entries)": [flat_dense, eye_copy_dense, nested_tuples_dense],
}
ARGS = {"translate": (1.0, 2.0, 3.0), "translatex": (1.0,), "translatey": (1.0,), "translatez": (1.0,),
        "rotatex": (30.0,), "rotatey": (30.0,), "rotatez": (30.0,), "rotate": (30.0, (1.0, 2.0, 3.0)),
        "scale": (1.0, 2.0, 3.0), "scalexyz": (2.0,), "lookat": ((1.0, 2.0, 3.0), (0.0, 0.0, 0.0))}


def per_call(fn, runs: int, number: int) -> float:
    return statistics.median(timeit.repeat(fn, number=number, repeat=runs)) / number * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--number", type=int, default=100_000)
    a = ap.parse_args()
    for group, ways in GROUPS.items():
        times = {fn.__name__: per_call(fn, a.runs, a.number) for fn in ways}
        best = min(times.values())
        print(group + ":")
        for name, t in times.items():
            print(f"  {name:22s} {t:5.2f} µs  {t / best:4.2f}x")
    print("the shipped transforms:")
    for cls in SHIPPED_TRANSFORMS:
        transform, args = cls(), ARGS[cls.name]
        print(f"  {cls.name:22s} {per_call(lambda: transform.matrix(args), a.runs, a.number):5.2f} µs")


if __name__ == "__main__":
    main()
