"""One page's share of the edit stream (the authority of CodeMirror's collab model): pushes in, what the page
has not seen out.

In: the page's pushes — CodeMirror change sets based on the version of the text the page had seen —
and the session's edit log (`session.py`). Out: the messages that bring the page up to the session's
version, in order: `updates` (the edits accepted since, the page's own among them, which is how it
learns that they were accepted: their acknowledgement), or a `reset` where the text was replaced from
outside (a reload, another script opened) or where the page's push could not be applied.

The server never guesses a version and never rebases. A push is applied only when it is based on
the current version. One based on an older version is refused as *behind*: the page receives the
updates it lacks (in this same stream, in order), rebases its edits over them with
`@codemirror/collab`'s `receiveUpdates`, and pushes again. CodeMirror's own rebasing is used, rather
than operational transform written again in Python, because it is the one the editor already trusts
for its history and selections, and so the server stays an ordering of whole change sets. A push
that cannot be applied (it does not fit the text, it names a version the server never had, it would
make the script larger than the studio can read) is refused for good: the page is sent the server's
text as a reset, and takes it before it sends another edit. Edits made before a reset are never
rebased over it (they belonged to another text): the page drops them, and its undo history keeps
them (`frontend/src/collab.js`).

Each page gets a client id from the server (`c1`, `c2`, ..., counted by the studio); a push carrying another page's id is
refused, so one page cannot make another mistake an edit for its own.
"""

from __future__ import annotations

from .session import Reset, Session, Update


class Feed:
    """What one page has been sent of the session's edit log (`delivered`: the version it is brought to)."""

    def __init__(self, session: Session, client: str) -> None:
        self.session = session
        self.client = client
        self.delivered: int | None = None

    def start(self) -> tuple[str, int]:
        """The text and version a page starts from (its `init`); the stream goes on from there."""
        with self.session.lock:
            self.delivered = self.session.version
            return self.session.text, self.session.version

    def catch_up(self) -> list[dict]:
        """The messages that bring the page from `delivered` to the session's version."""
        if self.delivered is None:
            return []
        entries, version = self.session.since(self.delivered)
        if entries is None:   # too far behind for the log: the whole text
            self.delivered = version
            return [self._reset(self.session.text, version, "the page was too far behind: it now shows the "
                                                            "studio's text")]
        out: list[dict] = []
        at = self.delivered
        run: list[dict] = []
        for entry in entries:
            if type(entry) is Update:
                run.append({"clientID": entry.client, "changes": entry.changes})
                continue
            if run:
                out.append({"type": "updates", "version": at, "updates": run})
                at += len(run)
                run = []
            at += 1
            out.append(self._reset(entry.text, at, entry.reason))
        if run:
            out.append({"type": "updates", "version": at, "updates": run})
        self.delivered = version
        return out

    def push(self, version: int, updates: list[dict]) -> tuple[list[dict], bool]:
        """A page's push: the messages answering it (a refusal, then what the page lacks, its own
        updates among them when they were accepted) and whether the text changed."""
        foreign = [u["clientID"] for u in updates if u["clientID"] != self.client]
        if foreign:
            pushed = None
            reason = f"an edit signed {foreign[0]!r}, not by this page ({self.client!r})"
        else:
            pushed = self.session.push(version, [(u["clientID"], u["changes"]) for u in updates])
            reason = pushed.reason
        if pushed is not None and pushed.status == "accepted":
            return self.catch_up(), True
        if pushed is not None and pushed.status == "behind":
            return [{"type": "refused", "reason": "behind", "version": pushed.version}, *self.catch_up()], False
        with self.session.lock:   # the page drops what it could not send and takes the server's text
            self.delivered = self.session.version
            return [{"type": "refused", "reason": reason},
                    self._reset(self.session.text, self.session.version, reason, refused=True)], False

    def _reset(self, text: str, version: int, reason: str, refused: bool = False) -> dict:
        s = self.session
        return {"type": "reset", "text": text, "version": version, "reason": reason, "refused": refused,
                "name": s.name, "dirty": s.dirty if refused else text != s.base.text}


__all__ = ["Feed", "Update", "Reset"]
