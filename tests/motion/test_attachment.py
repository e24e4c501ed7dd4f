"""Attachment switching: the cup changes parent with its world position continuous at the switch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import charli
from charli.errors import CharliError

CUP = (Path(__file__).parents[2] / "examples" / "motion" / "cup.charli").read_text()


def frame_of(k, n, path):
    return k.goto_frame(n).instance_frame(path)[0]


def test_the_cup_does_not_jump_when_the_hand_takes_it():
    switched = charli.loads(CUP)
    never = charli.loads(CUP.replace('attachment("table/top", 2,', 'attachment("table/top", 99,'))
    # frame 48 is t = 2 s exactly: one kernel has switched to the hand, the other has not
    a, b = frame_of(switched, 48, "cup"), frame_of(never, 48, "cup")
    assert switched.goto_frame(48) and switched.controllers["carry"].holder == 1
    assert np.max(np.abs(a - b)) < 1e-9


def test_before_the_switch_it_rides_the_table_and_after_it_the_hand():
    k = charli.loads(CUP.replace('"table/top", 2,', '"table/top", 2.01,'))  # between frames 48 and 49
    on_table = [np.linalg.inv(frame_of(k, n, "table/top")) @ frame_of(k, n, "cup") for n in (0, 20, 40, 48)]
    in_hand = [np.linalg.inv(frame_of(k, n, "hand/palm")) @ frame_of(k, n, "cup") for n in (49, 60, 80, 96)]
    for rel in on_table[1:]:
        assert np.max(np.abs(rel - on_table[0])) < 1e-9
    for rel in in_hand[1:]:
        assert np.max(np.abs(rel - in_hand[0])) < 1e-9
    assert np.max(np.abs(in_hand[0] - on_table[0])) > 0.1  # the parents differ, so the offsets do


def test_the_switch_is_an_event_between_frames():
    k = charli.loads(CUP.replace('"table/top", 2,', '"table/top", 2.01,'))
    k.goto_frame(48)
    assert k.controllers["carry"].holder == 0
    k.goto_frame(49)
    assert k.controllers["carry"].holder == 1
    assert k.captured("carry")[49]["holder"] == 2.0 and k.captured("carry")[48]["holder"] == 1.0


@pytest.mark.parametrize("args, message", [
    ('"table/top", 3, "hand/palm", 2, "table/top"', "must come in order of time"),
    ('"table/top", 2, "hand/palm", 3', "names no parent to switch to"),
    ('"table/top", 2, "hand/plam"', "no instance `hand/plam`"),
])
def test_bad_switches_are_placed_errors(args, message):
    k = charli.loads(CUP.replace('"table/top", 2, "hand/palm"', args))
    with pytest.raises(CharliError) as err:
        k.goto_frame(60)
    assert message in err.value.format()
