"""Reading what a picture shows without comparing exact pixels (shared by the render tests)."""

import os

import numpy as np

import charli

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "thesis")


def example(name):
    return charli.load(os.path.join(EXAMPLES, name))


def ink(pixels, background=(255, 255, 255), tolerance=12):
    """A boolean mask of the pixels that differ from the background."""
    return (np.abs(pixels.astype(int) - np.asarray(background)).max(axis=-1)) > tolerance


def centroid(mask):
    ys, xs = np.nonzero(mask)
    return xs.mean(), ys.mean()


def box(mask):
    """(x0, y0, x1, y1) of the drawn pixels."""
    ys, xs = np.nonzero(mask)
    return xs.min(), ys.min(), xs.max(), ys.max()


# a field of posts on a floor; one post slides across the field through the others' shadows and a
# second turns, and a third starts moving only after frame 4 (the still map is drawn again then)
FIELD = """
def field
    for i = 0 to 35
        cube(0.5) scale(1, 3, 1) translate(i % 6 - 2.5, 0.75, floor(i / 6) - 2.5);
    end;
end;
field;
cube(0.6) translate({-3 at 0 sec linear 3 at 10/24 sec}, 0.3, 0.5);
cube(0.7) rotatey({0 at 0 sec linear 90 at 10/24 sec}) translate(0.5, 2.2, -0.5);
cube(0.4) translate(-1, {2.5 at 4/24 sec linear 0.4 at 10/24 sec}, 1.8);
"""
