"""What one viewport holds of the scene, kept in step with the realisation by its change report.

In: a realisation after each update (and its `changes`). Out: `Packet`s that
bring the client from what it holds to the new instant — the first a whole
scene (every geometry once, every instance), then deltas: instances added and
removed, new world matrices of those whose transform changed, new looks of
those whose attributes changed, a new geometry reference for those whose
geometry changed. A geometry's vertices and faces travel once, when the first
instance of it appears, and the client is told to forget a geometry when its
last instance goes.

Instances have ids of their own (an index into `prims` moves when a rebuilt
realisation has primitives added or removed before it). Each instance is
labelled with the statement that made it and the *context* it stands in (the
references, instances of models, around it; a context is sent once and
names its parent): the page maps a statement to its instances itself, so a
highlight or a selection travels as a few statement ids whatever the number
of instances. Statement ids outlive a re-parse where the new statement takes
the place of the old one (paired as the instances are), so the page's labels
stay right without being sent again. When the realisation
follows the one mirrored — the same kernel, the next update — the change
report says what to send and the work is proportional to what changed. After
the script was parsed again (a new kernel, other record objects) there is no
change report between the two: the new realisation is compared with what the
client holds (geometries by their content, matrices and looks by value), so
an edit that moves one object sends that object alone.
"""

from __future__ import annotations

import hashlib
import itertools
from typing import Any

import numpy as np

from ..kernel.realisation import POP, PRIMITIVE, PUSH
from ..render.scene import DEFAULT_SURFACE, GeometryInfo
from ..scene import description as D
from .protocol import Packet

LINE_INK = (0.08, 0.08, 0.08)
NONE = -1
# look flags (the fifth float of a look): how an instance is drawn
FILL, WIRE, LINE = 0.0, 1.0, 2.0


def look_of(record, attrs) -> tuple[float, float, float, float, float]:
    """(r, g, b, opacity, kind) of a primitive, as the gl renderer chooses them (render.scene.layout)."""
    c = attrs.get("colour")
    op = float(attrs.get("opacity", 1.0))
    op = 0.0 if op < 0.0 else 1.0 if op > 1.0 else op
    if record.role == "line":
        rgb, kind = (c if c is not None else LINE_INK), LINE
    elif attrs.get("wireframe", False):
        rgb, kind = (c if c is not None else LINE_INK), WIRE
    else:
        rgb, kind = (c if c is not None else DEFAULT_SURFACE), FILL
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]), op, kind)


def drawable(record) -> bool:
    return (record.role == "surface" or record.role == "line") and record.geometry is not None


class EncodedGeometry:
    """A geometry as it travels: float32 vertices; faces as uint32 corners (fan-triangulated by the
    client) with each polygon's corner count, or no counts when every face is a triangle; line
    primitives as uint32 segment pairs."""

    __slots__ = ("role", "vertices", "index", "sizes", "digest", "orientation")

    def __init__(self, geometry, role: str) -> None:
        self.role = role
        # +1: closed and every face turns outwards (only front faces need drawing), -1 inwards, 0 neither
        self.orientation = GeometryInfo(geometry).orientation if role == "surface" else 0
        self.vertices = np.ascontiguousarray(geometry.vertices, dtype=np.float32).reshape(-1)
        if role == "line":
            segs = [(a, b) for chain in geometry.lines for a, b in zip(chain, chain[1:])]
            self.index = np.asarray(segs, dtype=np.uint32).reshape(-1)
            self.sizes = np.zeros(0, dtype=np.uint32)
        else:
            tris = geometry.triangles
            if len(tris) == geometry.face_count:     # every face a triangle: the triangles are the faces
                self.index = np.ascontiguousarray(tris, dtype=np.uint32).reshape(-1)
                self.sizes = np.zeros(0, dtype=np.uint32)
            else:
                faces = geometry.faces
                self.sizes = np.fromiter(map(len, faces), dtype=np.uint32, count=len(faces))
                self.index = np.fromiter(itertools.chain.from_iterable(faces), dtype=np.uint32,
                                         count=int(self.sizes.sum()))
        h = hashlib.blake2b(digest_size=16)
        for part in (role.encode(), self.vertices.tobytes(), self.index.tobytes(), self.sizes.tobytes()):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
        self.digest = h.digest()

    @property
    def nbytes(self) -> int:
        return 4 * (self.vertices.size + self.index.size + self.sizes.size)


class Geometries:
    """Geometry ids the client knows, by geometry object and by content, with their use counts."""

    def __init__(self) -> None:
        self.by_object: dict[int, tuple[Any, int]] = {}   # id(geometry) -> (geometry, gid); holds the object
        self.by_digest: dict[bytes, int] = {}
        self.encoded: dict[int, EncodedGeometry] = {}
        self.objects: dict[int, list[int]] = {}           # gid -> ids of the objects known to have it
        self.refs: dict[int, int] = {}
        self._next = itertools.count(1)

    def gid(self, geometry, role: str, fresh: list[int]) -> int:
        """The id of a geometry (new ones are appended to `fresh`, to be sent)."""
        hit = self.by_object.get(id(geometry))
        if hit is not None and hit[0] is geometry:
            return hit[1]
        enc = EncodedGeometry(geometry, role)
        gid = self.by_digest.get(enc.digest)
        if gid is None:
            gid = next(self._next)
            self.by_digest[enc.digest] = gid
            self.encoded[gid] = enc
            self.refs[gid] = 0
            fresh.append(gid)
        self.by_object[id(geometry)] = (geometry, gid)
        self.objects.setdefault(gid, []).append(id(geometry))
        return gid

    def use(self, gid: int) -> None:
        self.refs[gid] += 1

    def release(self, gid: int, dropped: list[int]) -> None:
        self.refs[gid] -= 1
        if self.refs[gid] == 0:
            dropped.append(gid)

    def retain(self, live: set[int]) -> None:
        """Forget the geometry objects (not the ids) outside `live`, a set of `id(geometry)`."""
        for oid in [o for o in self.by_object if o not in live]:
            _, gid = self.by_object.pop(oid)
            self.objects[gid].remove(oid)

    def forget(self, gids: list[int]) -> list[int]:
        """Drop the geometries still unused after a delta (a geometry both dropped and used again stays)."""
        gone = []
        for gid in dict.fromkeys(gids):
            if self.refs.get(gid, 1) != 0:
                continue
            enc = self.encoded.pop(gid)
            del self.by_digest[enc.digest], self.refs[gid]
            for oid in self.objects.pop(gid, ()):
                self.by_object.pop(oid, None)
            gone.append(gid)
        return gone


def statements_of(realisation) -> tuple[list, list]:
    """Per primitive of a realisation: the statement (item) that made it, and the references around it
    (the `Instance` items of the pushes it stands in), outermost first."""
    items: list = []
    chains: list = []
    chain: tuple = ()
    open_: list = []
    for r in realisation.records:
        k = r.kind
        if k is PUSH:
            open_.append(chain)
            if type(r.item) is D.Instance:
                chain = (*chain, r.item)
        elif k is POP:
            chain = open_.pop()
        elif k is PRIMITIVE:
            items.append(r.item)
            chains.append(chain)
    return items, chains


class Statements:
    """Ids of the statements behind what the client holds, and of the contexts (chains of references)
    they stand in. Context 0 is the script's top level; a context is (parent context, reference's id)."""

    def __init__(self) -> None:
        self.by_item: dict[int, tuple[Any, int]] = {}       # id(item) -> (item, statement id); holds the item
        self.contexts: dict[tuple[int, int], int] = {}      # (parent, sid) -> context id
        self.rows: dict[int, tuple[int, int]] = {0: (0, 0)}  # context id -> (parent, sid)
        self._next_sid = itertools.count(1)
        self._next_cid = itertools.count(1)

    def sid(self, item, claim: int | None = None, claimed: set | None = None) -> int:
        """The id of a statement (a new one unless known, or `claim` when that is free to inherit)."""
        hit = self.by_item.get(id(item))
        if hit is not None:
            return hit[1]
        if claim is not None and claimed is not None and claim not in claimed:
            sid = claim
        else:
            sid = next(self._next_sid)
        if claimed is not None:
            claimed.add(sid)
        self.by_item[id(item)] = (item, sid)
        return sid

    def context(self, sids: tuple, fresh: list) -> int:
        """The id of the context a chain of reference ids makes (new rows appended to `fresh`)."""
        cid = 0
        for sid in sids:
            nxt = self.contexts.get((cid, sid))
            if nxt is None:
                nxt = self.contexts[(cid, sid)] = next(self._next_cid)
                self.rows[nxt] = (cid, sid)
                fresh.append((nxt, cid, sid))
            cid = nxt
        return cid

    def chain(self, cid: int) -> list[int]:
        """The reference ids of a context, outermost first."""
        out = []
        while cid:
            cid, sid = self.rows[cid]
            out.append(sid)
        return out[::-1]

    def known(self):
        """(item, id) of every statement known."""
        return self.by_item.values()


class Mirror:
    """The client's copy of the scene: an instance id per primitive, and each instance's geometry id,
    look and matrix as last sent."""

    def __init__(self) -> None:
        self.geometries = Geometries()
        self.ids: list[int] = []                     # per primitive of the realisation mirrored: id or NONE
        self.gids: dict[int, int] = {}               # instance id -> geometry id
        self.looks: dict[int, tuple] = {}            # instance id -> look
        self.matrices: dict[int, np.ndarray] = {}    # instance id -> 16 float32, column-major
        self.labels: dict[int, tuple[int, int]] = {}  # instance id -> (statement id, context id)
        self.statements = Statements()
        self.stale = False                            # labels to check before statements are named
        self._walk: tuple | None = None               # statements_of the realisation being synced
        self.kernel: Any = None
        self.update: int | None = None
        self.camera: Any = None
        self._next = itertools.count(1)

    # -------------------------------------------------------------------- entry point
    def sync(self, kernel, realisation, frame: int, time: float, version: int | None = None) -> Packet:
        """The packet that brings the client to `realisation` (the kernel's current one, cast for
        drawing): a whole scene the first time, else a delta. `version`: of the text it realises."""
        update = kernel.realisation.update
        first = self.kernel is None
        follows = (kernel is self.kernel and self.update is not None and update == self.update + 1)
        delta = _Delta()
        self._walk = None
        if first:
            self._rebuild(realisation, delta)
        elif follows and not _replaced(realisation.changes, len(self.ids), len(realisation.prims)):
            self._follow(realisation, realisation.changes, delta)
            if realisation.changes.rebuilt:   # an edit: statements may be new objects (see `labels`)
                self.stale = True
        else:
            self._compare(realisation, delta)
            self._relabel(realisation, delta)
            self.stale = False
        self.kernel, self.update = kernel, update
        header: dict[str, Any] = {"type": "scene" if first else "delta", "frame": frame, "time": time,
                                  "version": version}
        camera = _camera(realisation)
        if first or camera != self.camera:
            header["camera"] = camera
            self.camera = camera
        self._walk = None
        return delta.packet(header, self.geometries)

    def relabelled(self, kernel, realisation, frame: int, time: float, version: int | None = None) -> Packet | None:
        """The packet that relabels instances whose statements an edit made anew (None when none may
        have): done when a highlight or a pick asks, not in the way of the scene's own packet."""
        if not self.stale or self.kernel is not kernel:
            return None
        self.stale = False
        delta = _Delta()
        self._walk = None
        self._relabel(realisation, delta)
        self._walk = None
        if not delta.relabelled and not delta.contexts:
            return None
        return delta.packet({"type": "delta", "frame": frame, "time": time, "version": version}, self.geometries)

    def distrust(self) -> None:
        """The next sync compares by value: an update failed part way, or ran on another kernel."""
        self.update = None

    # -------------------------------------------------------------------- three ways to follow
    def _relabel(self, realisation, delta: "_Delta") -> None:
        """After an update that rebuilt the realisation (or a new kernel): the statement table made
        afresh from the statements behind the instances now, a statement that is the same object
        keeping its id, a new one inheriting the id of the statement behind the instance whose place
        it takes; the instances whose labels change are relabelled (or, added in this packet, sent
        with their new labels)."""
        if self._walk is None:
            self._walk = statements_of(realisation)
        items, chains = self._walk
        st = self.statements
        previous, st.by_item = st.by_item, {}
        claimed: set = set()
        for i, iid in enumerate(self.ids):        # the same objects keep their ids
            if iid == NONE:
                continue
            for it in (items[i], *chains[i]):
                hit = previous.get(id(it))
                if hit is not None and id(it) not in st.by_item:
                    st.by_item[id(it)] = hit
                    claimed.add(hit[1])
        added = {a[0]: k for k, a in enumerate(delta.added)}
        contexts: dict[int, int] = {}             # id(chain) -> its context (siblings share a chain)
        labels = self.labels
        for i, iid in enumerate(self.ids):
            if iid == NONE:
                continue
            old = labels[iid]
            item, chain = items[i], chains[i]
            hit = st.by_item.get(id(item))
            sid = hit[1] if hit is not None else st.sid(item, old[0], claimed)
            cid = contexts.get(id(chain))
            if cid is None:
                cid = contexts[id(chain)] = self._context_of(chain, old[1], claimed, delta)
            if (sid, cid) != old:
                labels[iid] = label = (sid, cid)
                k = added.get(iid)
                if k is None:
                    delta.relabelled.append((iid, label))
                else:
                    delta.added[k] = (*delta.added[k][:4], label)

    def _context_of(self, chain: tuple, claim: int | None, claimed: set | None, delta: "_Delta") -> int:
        """The context of a chain of references, its statements inheriting the ids of the chain of the
        context `claim` where it is as long."""
        st = self.statements
        hints = st.chain(claim) if claim is not None else ()
        if len(hints) != len(chain):
            hints = [None] * len(chain)
        return st.context(tuple(st.sid(ref, h, claimed) for ref, h in zip(chain, hints)), delta.contexts)

    def _label(self, realisation, i: int, delta: "_Delta", claimed: set | None = None) -> tuple[int, int]:
        """(statement id, context id) of primitive i."""
        if self._walk is None:
            self._walk = statements_of(realisation)
        items, chains = self._walk
        return self.statements.sid(items[i], None, claimed), self._context_of(chains[i], None, claimed, delta)

    def _add(self, realisation, i: int, delta: "_Delta") -> int:
        rec = realisation.prims[i]
        if not drawable(rec):
            return NONE
        iid = next(self._next)
        gid = self.geometries.gid(rec.geometry, rec.role, delta.fresh)
        self.geometries.use(gid)
        look = look_of(rec, realisation.attributes()[i])
        m = _column_major(realisation.world[i])
        label = self._label(realisation, i, delta, delta.claimed)
        self.gids[iid], self.looks[iid], self.matrices[iid], self.labels[iid] = gid, look, m, label
        delta.added.append((iid, gid, look, m, label))
        return iid

    def _remove(self, iid: int, delta: "_Delta") -> None:
        if iid == NONE:
            return
        self.geometries.release(self.gids.pop(iid), delta.dropped)
        del self.looks[iid], self.matrices[iid], self.labels[iid]
        delta.removed.append(iid)

    def _rebuild(self, realisation, delta: "_Delta") -> None:
        self.ids = [self._add(realisation, i, delta) for i in range(len(realisation.prims))]

    def _refresh(self, realisation, i: int, iid: int, aspects, delta: "_Delta") -> int:
        """Send what changed of primitive i (mirrored as iid); returns its id (a new one when it
        became drawable or stopped being so)."""
        rec = realisation.prims[i]
        if iid == NONE or not drawable(rec):
            if iid == NONE and not drawable(rec):
                return NONE
            self._remove(iid, delta)
            return self._add(realisation, i, delta)
        if "geometry" in aspects:
            gid = self.geometries.gid(rec.geometry, rec.role, delta.fresh)
            old = self.gids[iid]
            if gid != old:
                self.geometries.use(gid)
                self.geometries.release(old, delta.dropped)
                self.gids[iid] = gid
                delta.reshaped.append((iid, gid))
        if "transform" in aspects:
            m = _column_major(realisation.world[i])
            if not np.array_equal(m, self.matrices[iid]):
                self.matrices[iid] = m
                delta.moved.append((iid, m))
        if "attributes" in aspects or "geometry" in aspects:   # a new record may have another role
            look = look_of(rec, realisation.attributes()[i])
            if look != self.looks[iid]:
                self.looks[iid] = look
                delta.looks.append((iid, look))
        return iid

    def _reuse(self, realisation, i: int, iid: int, delta: "_Delta") -> int:
        """Primitive i (drawable) mirrored as the instance iid, which stood for a removed one: its
        geometry, matrix, look and label sent where they differ."""
        iid = self._refresh(realisation, i, iid, ("geometry", "transform", "attributes"), delta)
        label = self._label(realisation, i, delta, delta.claimed)
        if label != self.labels[iid]:
            self.labels[iid] = label
            delta.relabelled.append((iid, label))
        return iid

    def _follow(self, realisation, changes, delta: "_Delta") -> None:
        """The realisation follows the one mirrored: send what its change report names."""
        if changes.empty:
            return
        if changes.added or changes.removed:
            removed, added = set(changes.removed), set(changes.added)
            kept = iter([iid for j, iid in enumerate(self.ids) if j not in removed])
            # a removed instance's id is given to an added primitive, in order: what differs between
            # the two is sent (an edited statement's new records stand where the old ones stood)
            spare = [iid for iid in (self.ids[j] for j in sorted(removed)) if iid != NONE][::-1]
            prims = realisation.prims
            ids = []
            for i in range(len(prims)):
                if i not in added:
                    ids.append(next(kept))
                elif spare and drawable(prims[i]):
                    ids.append(self._reuse(realisation, i, spare.pop(), delta))
                else:
                    ids.append(self._add(realisation, i, delta))
            for iid in spare:
                self._remove(iid, delta)
            self.ids = ids
        for i, aspects in changes.dirtied.items():
            self.ids[i] = self._refresh(realisation, i, self.ids[i], aspects, delta)

    def _compare(self, realisation, delta: "_Delta") -> None:
        """No change report relates the two (the script was parsed again): compare by value. The old
        and new primitives are paired by position, after a common prefix and suffix of the same
        geometries when their numbers differ; the rest are removed and added."""
        prims = realisation.prims
        old = self.ids
        new_gids = [self.geometries.gid(p.geometry, p.role, delta.fresh) if drawable(p) else NONE for p in prims]
        old_gids = [self.gids[i] if i != NONE else NONE for i in old]
        n, m = len(old), len(prims)
        if n == m:
            head, tail = n, 0
        else:
            head = 0
            while head < min(n, m) and old_gids[head] == new_gids[head]:
                head += 1
            tail = 0
            while tail < min(n, m) - head and old_gids[n - 1 - tail] == new_gids[m - 1 - tail]:
                tail += 1
        pairs = [(j, j) for j in range(head)] + [(n - tail + k, m - tail + k) for k in range(tail)]
        paired_old = {j for j, _ in pairs}
        for j in range(n):
            if j not in paired_old:
                self._remove(old[j], delta)
        ids = [NONE] * m
        everything = frozenset(("geometry", "transform", "attributes"))
        # the instances that stay drawn: their matrices compared at once, the rest one by one
        kept = [(j, i) for j, i in pairs if old[j] != NONE and new_gids[i] != NONE]
        if kept:
            world = np.asarray(realisation.world, dtype=np.float32)
            now = world[[i for _, i in kept]].transpose(0, 2, 1).reshape(len(kept), 16)
            before = np.stack([self.matrices[old[j]] for j, _ in kept])
            moved = (now != before).any(axis=1)
            attrs = realisation.attributes()
            seen: dict = {}   # (role, id(attributes)) -> look: primitives share their attribute dicts
            for k, (j, i) in enumerate(kept):
                iid = ids[i] = old[j]
                gid = new_gids[i]
                if gid != self.gids[iid]:
                    self.geometries.use(gid)
                    self.geometries.release(self.gids[iid], delta.dropped)
                    self.gids[iid] = gid
                    delta.reshaped.append((iid, gid))
                if moved[k]:
                    self.matrices[iid] = m_ = np.ascontiguousarray(now[k])
                    delta.moved.append((iid, m_))
                a, role = attrs[i], prims[i].role
                look = seen.get((role, id(a)))
                if look is None:
                    look = seen[(role, id(a))] = look_of(prims[i], a)
                if look != self.looks[iid]:
                    self.looks[iid] = look
                    delta.looks.append((iid, look))
        for j, i in pairs:
            if old[j] == NONE or new_gids[i] == NONE:
                ids[i] = self._refresh(realisation, i, old[j], everything, delta)
        for i in range(head, m - tail):
            ids[i] = self._add(realisation, i, delta)
        self.ids = ids
        # the old kernel's geometry objects are not needed to recognise anything any more
        self.geometries.retain({id(p.geometry) for p in prims})   # (None and lights too: harmless)

    # -------------------------------------------------------------------- queries
    def instances_of(self, indices) -> list[int]:
        """The instance ids of primitives (indices into the mirrored realisation's prims)."""
        ids = self.ids
        return [ids[i] for i in indices if 0 <= i < len(ids) and ids[i] != NONE]

    def statement_ids(self, items) -> list[int]:
        """The ids of those statements that made something the client holds (or stand around it)."""
        known = self.statements.by_item
        return sorted({known[id(it)][1] for it in items if id(it) in known})

    def index_of(self, iid: int) -> int | None:
        try:
            return self.ids.index(iid)
        except ValueError:
            return None

    @property
    def instance_count(self) -> int:
        return len(self.gids)


class _Delta:
    """The parts of one scene message, gathered while following a change."""

    def __init__(self) -> None:
        self.fresh: list[int] = []      # geometry ids to send
        self.dropped: list[int] = []    # geometry ids whose last instance went (candidates)
        self.added: list[tuple] = []
        self.removed: list[int] = []
        self.moved: list[tuple] = []
        self.looks: list[tuple] = []
        self.reshaped: list[tuple] = []
        self.relabelled: list[tuple] = []   # (instance id, (statement id, context id))
        self.contexts: list[tuple] = []     # new contexts: (id, parent, statement id)
        self.claimed: set | None = None     # statement ids taken while comparing with a new description

    def packet(self, header: dict, geometries: Geometries) -> Packet:
        gone = geometries.forget(self.dropped)
        fresh = [g for g in self.fresh if g in geometries.encoded]
        header.update(geometries=[{"id": g, "role": geometries.encoded[g].role,
                                   "vertices": int(geometries.encoded[g].vertices.size),
                                   "index": int(geometries.encoded[g].index.size),
                                   "sizes": int(geometries.encoded[g].sizes.size),
                                   "orientation": geometries.encoded[g].orientation} for g in fresh],
                      drop=gone, added=len(self.added), removed=len(self.removed), moved=len(self.moved),
                      looks=len(self.looks), reshaped=len(self.reshaped), relabelled=len(self.relabelled),
                      contexts=len(self.contexts))
        p = Packet(header)
        if fresh:
            encs = [geometries.encoded[g] for g in fresh]
            p.add("geometry.vertices", "f32", np.concatenate([e.vertices for e in encs]))
            p.add("geometry.index", "u32", np.concatenate([e.index for e in encs]))
            p.add("geometry.sizes", "u32", np.concatenate([e.sizes for e in encs]))
        if self.added:
            p.add("added.id", "u32", [a[0] for a in self.added])
            p.add("added.geometry", "u32", [a[1] for a in self.added])
            p.add("added.look", "f32", [a[2] for a in self.added])
            p.add("added.matrix", "f32", np.stack([a[3] for a in self.added]))
            p.add("added.statement", "u32", [a[4][0] for a in self.added])
            p.add("added.context", "u32", [a[4][1] for a in self.added])
        if self.removed:
            p.add("removed.id", "u32", self.removed)
        if self.moved:
            p.add("moved.id", "u32", [a[0] for a in self.moved])
            p.add("moved.matrix", "f32", np.stack([a[1] for a in self.moved]))
        if self.looks:
            p.add("looks.id", "u32", [a[0] for a in self.looks])
            p.add("looks.look", "f32", [a[1] for a in self.looks])
        if self.reshaped:
            p.add("reshaped.id", "u32", [a[0] for a in self.reshaped])
            p.add("reshaped.geometry", "u32", [a[1] for a in self.reshaped])
        if self.contexts:
            p.add("contexts.id", "u32", [c[0] for c in self.contexts])
            p.add("contexts.parent", "u32", [c[1] for c in self.contexts])
            p.add("contexts.statement", "u32", [c[2] for c in self.contexts])
        if self.relabelled:
            p.add("relabelled.id", "u32", [a[0] for a in self.relabelled])
            p.add("relabelled.statement", "u32", [a[1][0] for a in self.relabelled])
            p.add("relabelled.context", "u32", [a[1][1] for a in self.relabelled])
        return p


def _replaced(changes, before: int, now: int) -> bool:
    """Whether a change report says every primitive was replaced (a text read whole, a patch that
    failed part way): compared by value instead, the page is sent only what differs."""
    return bool(changes.rebuilt and before and len(changes.removed) == before and len(changes.added) == now)


def _column_major(m: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(m, dtype=np.float32).T).reshape(16)


def _camera(realisation) -> dict | None:
    """The scene's first camera (column-major world matrix and vertical field of view), or None."""
    cams = realisation.cameras
    if not cams:
        return None
    cam = cams[0]
    fov = float(cam.params[0]) if cam.params else 45.0
    return {"matrix": [float(x) for x in _column_major(cam.world_matrix)], "fov": fov}
