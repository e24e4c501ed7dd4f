"""A turn by 0 is the identity to the bit, so the kernel passes over it in a statement's product.

`rotatey(spin)` with `spin` 0 (bench/idioms.py's W2-model) and `rotatey(time * 90 * 0)` (W2-expr)
realise ten thousand such records a traversal: their matrices must be the one shared identity,
which `charli.kernel.records.chain` skips, not an identity holding a -0.0, which it multiplies.
"""

import numpy as np
import pytest

import charli
from charli.kernel.settings import IDENTITY

EYE = np.eye(4).tobytes()


def transforms(k, name: str) -> list:
    return [r for r in k.realisation if r.kind == "transform" and r.name == name]


@pytest.mark.parametrize("name", ["rotatex", "rotatey", "rotatez"])
@pytest.mark.parametrize("deg", ["0", "360", "-360", "time * 0"])
def test_a_turn_by_a_whole_number_of_turns_is_the_identity_to_the_bit(name, deg):
    k = charli.loads(f"cube(1) {name}({deg}) translate(1, 2, 3);")
    (r,) = transforms(k, name)
    assert r.matrix.tobytes() == EYE


@pytest.mark.parametrize("name, diagonal", [("rotatex", (1, -1, -1, 1)), ("rotatey", (-1, 1, -1, 1)),
                                            ("rotatez", (-1, -1, 1, 1))])
def test_a_half_turn_holds_no_negative_zero(name, diagonal):
    k = charli.loads(f"cube(1) {name}(180);")
    (r,) = transforms(k, name)
    assert r.matrix.tobytes() == np.diag(np.array(diagonal, dtype=float)).tobytes()


def test_turns_by_zero_in_a_loop_share_the_one_identity():
    k = charli.loads("""def tile(i, spin)
    cube(0.8) rotatey(spin) translate(i, 0, 0);
end;
for i = 0 to 9
    if (i = 5)
        tile(i, {0 at 0 sec linear 360 at 4 sec});
    else
        tile(i, 0);
    end;
end;
for i = 0 to 9
    cube(0.5) rotatey(time * 90 * (i = 5)) translate(i, 1, 0);
end;
""")
    k.goto_frame(6)
    turns = transforms(k, "rotatey")
    still = [r for r in turns if r.params == (0.0,)]
    assert len(turns) == 20 and len(still) == 18
    assert all(r.matrix is IDENTITY for r in still)
    # and the world matrix of a still cube is its translation alone
    worlds = [w for _, w, _ in k.realisation.primitives()]
    assert worlds[0].tolist() == np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]).tolist()
