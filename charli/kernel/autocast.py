"""Automatic casting (thesis §3.4.3): a realisation in, the same scene in types a renderer accepts out.

A renderer lists the primitive types it can draw; every other primitive is
cast along the cheapest chain of conversions into an accepted type, and the
result is cached by the record (records are values: the same record is cast
once, however many instances and frames share it). Blobs left for automatic
casting are soft objects of one field: they are polygonised *together*, so
they blend, and the combined surface depends on every blob's place — it is
volatile, recomputed whenever any blob or its world matrix changed, following
change (thesis §3.4.4): re-marched only around the blobs that moved, the rest
of the surface kept (`softobjects.BlobSurfaces`, one per accepted set of
types). `casts_performed` counts the conversions run, a blend followed from
the last one included.
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliError
from ..types.casting import apply_chain, find_chain
from .realisation import PRIMITIVE, Realisation, Record

IDENTITY = np.eye(4)
CACHE_LIMIT = 4096


class AutoCaster:
    """Casts for one kernel, with their caches."""

    def __init__(self, registry, settings) -> None:
        self.registry = registry
        self.settings = settings
        self.by_record: dict = {}   # id(record) -> (record, [converted records])
        self.blended: dict = {}     # blob inputs -> the blended mesh record
        self.follow: dict = {}      # accepts -> what the blend's conversions keep to follow change
        self.previous: dict = {}    # accepts -> the last realisation made for it
        self.casts_performed = 0

    def realisation_for(self, r: Realisation, accepts: frozenset) -> Realisation:
        if all(p.name in accepts for p in r.prims):
            return r
        reg = self.registry
        blob_indices = [i for i, p in enumerate(r.prims) if p.name not in accepts and p.name == "blob"]
        blended = self.blend(r, blob_indices, accepts) if blob_indices else None
        records, prims, world = [], [], []
        p = 0
        for rec in r.records:
            if rec.kind is not PRIMITIVE:
                records.append(rec)
                continue
            i = p
            p += 1
            if rec.name in accepts:
                records.append(rec)
                prims.append(rec)
                world.append(r.world[i])
            elif rec.name == "blob":
                if i == blob_indices[0]:  # the blended surface stands where the first blob stood,
                    records.append(blended)  # in that blob's local coordinates (see blend)
                    prims.append(blended)
                    world.append(r.world[i])
            else:
                for made in self.cast(rec, accepts, reg):
                    records.append(made)
                    prims.append(made)
                    world.append(r.world[i])
        out = Realisation(records, prims, np.array(world).reshape(-1, 4, 4),
                          previous=self.previous.get(accepts))
        self.previous[accepts] = out
        return out

    def cast(self, rec: Record, accepts: frozenset, reg) -> list[Record]:
        hit = self.by_record.get(id(rec))
        if hit is not None and hit[0] is rec:
            return hit[1]
        chain = find_chain(reg.conversions, rec.name, set(accepts))
        if chain is None:
            raise CharliError(f"cannot cast `{rec.name}` primitives to a type this renderer draws "
                              f"({', '.join(sorted(accepts))}): no chain of conversions leads there")
        target = reg.primitives[chain[-1].target] if chain else rec.type
        geometries = apply_chain(chain, [(rec.geometry, IDENTITY)], self.settings.build)
        self.casts_performed += 1
        made = [Record(PRIMITIVE, target.name, (), rec.item, geometry=g, role=target.role, type=target)
                for g in geometries]
        if len(self.by_record) >= CACHE_LIMIT:
            self.by_record.clear()
        self.by_record[id(rec)] = (rec, made)
        return made

    def blend(self, r: Realisation, indices: list[int], accepts: frozenset) -> Record:
        key = tuple((id(r.prims[i]), r.world[i].tobytes()) for i in indices)
        hit = self.blended.get(key)
        if hit is not None and all(r.prims[i] is rec for i, rec in zip(indices, hit[0])):
            return hit[1]
        reg = self.registry
        chain = find_chain(reg.conversions, "blob", set(accepts))
        if chain is None:
            raise CharliError("cannot cast blobs to a type this renderer draws")
        # polygonised in world space, then expressed in the first blob's local coordinates, so that
        # its world matrix and the record's place in the stream agree
        place = np.array(r.world[indices[0]])
        try:
            back = np.linalg.inv(place)
        except np.linalg.LinAlgError:
            back, place = IDENTITY, IDENTITY
        pieces = [(r.prims[i].geometry, back @ r.world[i]) for i in indices]
        geometries = apply_chain(chain, pieces, self.settings.build, self.follow.setdefault(accepts, {}))
        self.casts_performed += 1
        target = reg.primitives[chain[-1].target]
        first = r.prims[indices[0]]
        rec = Record(PRIMITIVE, target.name, (), first.item, geometry=geometries[0], role=target.role, type=target)
        self.blended = {key: ([r.prims[i] for i in indices], rec)}  # volatile: only the latest is kept
        return rec
