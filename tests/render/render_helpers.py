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
