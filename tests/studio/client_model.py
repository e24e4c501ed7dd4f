"""A client of the studio's scene packets in Python, as the page applies them (frontend/src/viewport.js),
and what a fresh realisation says the client should hold: the two are compared in the tests."""

from __future__ import annotations

import numpy as np

from charli.studio.mirror import EncodedGeometry, drawable, look_of, statements_of
from charli.studio.protocol import decode_packet


class Client:
    """Geometries and instances as the page holds them after applying packets."""

    def __init__(self) -> None:
        self.geometries: dict[int, tuple] = {}
        self.instances: dict[int, dict] = {}
        self.contexts: dict[int, tuple[int, int]] = {}
        self.bytes: list[int] = []

    def apply(self, data: bytes) -> dict:
        header, s = decode_packet(data)
        self.bytes.append(len(data))
        if header["type"] == "scene":
            self.geometries.clear()
            self.instances.clear()
            self.contexts.clear()
        for k in range(header.get("contexts", 0)):
            cid = int(s["contexts.id"][k])
            assert cid not in self.contexts, "a context sent twice"
            self.contexts[cid] = (int(s["contexts.parent"][k]), int(s["contexts.statement"][k]))
        v = x = z = 0
        for g in header["geometries"]:
            assert g["id"] not in self.geometries, "a geometry sent twice"
            self.geometries[g["id"]] = (g["role"], s["geometry.vertices"][v:v + g["vertices"]].tobytes(),
                                        s["geometry.index"][x:x + g["index"]].tobytes(),
                                        s["geometry.sizes"][z:z + g["sizes"]].tobytes())
            v, x, z = v + g["vertices"], x + g["index"], z + g["sizes"]
        for iid in s.get("removed.id", ()):
            del self.instances[int(iid)]
        for k, iid in enumerate(s.get("added.id", ())):
            assert int(iid) not in self.instances, "an instance added twice"
            gid = int(s["added.geometry"][k])
            assert gid in self.geometries, "an instance of a geometry the client does not have"
            self.instances[int(iid)] = {"gid": gid, "look": tuple(s["added.look"][k * 5:k * 5 + 5].tolist()),
                                        "matrix": s["added.matrix"][k * 16:k * 16 + 16].copy(),
                                        "label": (int(s["added.statement"][k]), int(s["added.context"][k]))}
        for k, iid in enumerate(s.get("relabelled.id", ())):
            self.instances[int(iid)]["label"] = (int(s["relabelled.statement"][k]), int(s["relabelled.context"][k]))
        for k, iid in enumerate(s.get("reshaped.id", ())):
            gid = int(s["reshaped.geometry"][k])
            assert gid in self.geometries
            self.instances[int(iid)]["gid"] = gid
        for k, iid in enumerate(s.get("looks.id", ())):
            self.instances[int(iid)]["look"] = tuple(s["looks.look"][k * 5:k * 5 + 5].tolist())
        for k, iid in enumerate(s.get("moved.id", ())):
            self.instances[int(iid)]["matrix"] = s["moved.matrix"][k * 16:k * 16 + 16].copy()
        for gid in header["drop"]:
            assert not any(i["gid"] == gid for i in self.instances.values()), "a geometry dropped while in use"
            del self.geometries[gid]
        return header

    def chain(self, cid: int) -> list[int]:
        out = []
        while cid:
            assert cid in self.contexts, "an instance in a context never sent"
            cid, sid = self.contexts[cid]
            out.append(sid)
        return out[::-1]

    def instances_of(self, statements) -> list[int]:
        """The instances the page highlights for statement ids (as frontend/src/highlight.js finds them)."""
        wanted = set(statements)
        return sorted(i for i, inst in self.instances.items()
                      if inst["label"][0] in wanted or wanted.intersection(self.chain(inst["label"][1])))

    def labelled(self, mirror) -> list:
        """Per instance: what `picture` holds, with the statement and the references it stands in (the
        description's items, by identity, through the mirror's ids)."""
        items = {sid: item for item, sid in mirror.statements.known()}
        out = []
        for inst in self.instances.values():
            sid, cid = inst["label"]
            out.append((self.geometries[inst["gid"]], np.asarray(inst["matrix"], dtype=np.float32).tobytes(),
                        id(items[sid]), tuple(id(items[r]) for r in self.chain(cid))))
        return sorted(out)

    def picture(self) -> list:
        """What the client draws: (geometry content, look, matrix) of every instance, sorted."""
        out = []
        for inst in self.instances.values():
            out.append((self.geometries[inst["gid"]], tuple(np.float32(inst["look"]).tolist()),
                        np.asarray(inst["matrix"], dtype=np.float32).tobytes()))
        return sorted(out)


def expected_picture(realisation) -> list:
    """What a client should draw for a realisation (every drawable primitive, in world space)."""
    attrs = realisation.attributes()
    out = []
    for i, rec in enumerate(realisation.prims):
        if not drawable(rec):
            continue
        enc = EncodedGeometry(rec.geometry, rec.role)
        geometry = (rec.role, enc.vertices.tobytes(), enc.index.tobytes(), enc.sizes.tobytes())
        m = np.ascontiguousarray(np.asarray(realisation.world[i], dtype=np.float32).T).reshape(16)
        out.append((geometry, tuple(np.float32(look_of(rec, attrs[i])).tolist()), m.tobytes()))
    return sorted(out)


def expected_labelled(realisation) -> list:
    """What `Client.labelled` should hold for a realisation."""
    items, chains = statements_of(realisation)
    out = []
    for i, rec in enumerate(realisation.prims):
        if not drawable(rec):
            continue
        enc = EncodedGeometry(rec.geometry, rec.role)
        geometry = (rec.role, enc.vertices.tobytes(), enc.index.tobytes(), enc.sizes.tobytes())
        m = np.ascontiguousarray(np.asarray(realisation.world[i], dtype=np.float32).T).reshape(16)
        out.append((geometry, m.tobytes(), id(items[i]), tuple(id(r) for r in chains[i])))
    return sorted(out)
