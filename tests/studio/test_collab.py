"""No lost edit, whatever the pages do: the server's edit stream (charli/studio/collab.py) and the pages'
rebasing (frontend/src/collab.js, @codemirror/collab) under random interleavings.

Two to five simulated pages, each a CodeMirror state running the page's own collab code under Node
(frontend/tools/collab_clients.mjs), edit one script at once: they insert tokens (`[c2-7]`) and delete
runs of filler, while the test plays the network, delivering each message when it chooses — a push to
the server, the server's answer or another page's update to a page, the server's notice that a page
should catch up. At the end every page shows the server's text, nothing unconfirmed, and every edit a
page had acknowledged is in the text, once; and since nothing here can be refused for good, every edit
made was acknowledged.

Needs Node and the front end's packages (`make studio-assets` or `cd frontend && npm ci`); skipped
without them, except in CI (CHARLI_REQUIRE_NODE=1), where their absence fails.
"""

from __future__ import annotations

import json
import os
import subprocess

import pytest
from hypothesis import given
from hypothesis import strategies as st

from charli.studio.collab import Feed
from charli.studio.session import Session

from studio_node import FRONTEND, node_or_skip

DRIVER = os.path.join(FRONTEND, "tools", "collab_clients.mjs")
FILLER = "." * 30 + "\n" + "." * 30


class Pages:
    """The Node process holding the simulated pages."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([node_or_skip(), DRIVER], cwd=FRONTEND, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def ask(self, **cmd) -> dict:
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        answer = json.loads(self.proc.stdout.readline())
        assert "error" not in answer, answer["error"]
        return answer

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def pages():
    p = Pages()
    yield p
    p.close()


class Network:
    """The server (a session and one feed a page) and the messages in flight, each way, per page."""

    def __init__(self, pages: Pages, path, n: int) -> None:
        path.write_text(FILLER)
        self.pages = pages
        self.session = Session(path)
        self.feeds = [Feed(self.session, f"c{k + 1}") for k in range(n)]
        self.up = [[] for _ in range(n)]      # page -> server
        self.down = [[] for _ in range(n)]    # server -> page
        self.notices = [0] * n                # catch-ups the server owes a page
        self.made: list[str] = []
        self.acked: set[str] = set()
        pages.ask(op="reset")
        for k, feed in enumerate(self.feeds):
            text, version = feed.start()
            pages.ask(op="client", id=k, text=text, version=version, clientID=feed.client)

    def edit(self, k: int, kind: str, at: float, size: int) -> None:
        token = f"[c{k + 1}-{len(self.made)}]"
        if kind == "insert":
            self.made.append(token)
        self.up[k] += self.pages.ask(op="edit", id=k, kind=kind, at=at, size=size, token=token)["out"]

    def send(self, k: int) -> None:
        """The server takes page k's next message (a push), as a connection does."""
        msg = self.up[k].pop(0)
        assert msg["type"] == "push"
        answers, changed = self.feeds[k].push(msg["version"], msg["updates"])
        self.down[k] += answers
        if changed:
            for j in range(len(self.feeds)):
                if j != k:
                    self.notices[j] += 1

    def notice(self, k: int) -> None:
        self.notices[k] -= 1
        self.down[k] += self.feeds[k].catch_up()

    def receive(self, k: int) -> None:
        answer = self.pages.ask(op="deliver", id=k, msg=self.down[k].pop(0))
        self.acked.update(answer["acked"])
        self.up[k] += answer["out"]

    def step(self, action: tuple) -> None:
        kind, k = action[0], action[1] % len(self.feeds)
        if kind == "edit":
            self.edit(k, *action[2:])
        elif kind == "send" and self.up[k]:
            self.send(k)
        elif kind == "notice" and self.notices[k]:
            self.notice(k)
        elif kind == "receive" and self.down[k]:
            self.receive(k)

    def settle(self) -> None:
        for _ in range(10_000):
            busy = False
            for k in range(len(self.feeds)):
                for queue, act in ((self.up[k], self.send), (self.notices[k], self.notice), (self.down[k], self.receive)):
                    if queue:
                        act(k)
                        busy = True
            if not busy:
                return
        raise AssertionError("the pages and the server never settled")


ACTIONS = st.one_of(
    st.tuples(st.just("edit"), st.integers(0, 4), st.sampled_from(["insert", "insert", "delete"]),
              st.floats(0, 1), st.integers(1, 6)),
    st.tuples(st.sampled_from(["send", "notice", "receive", "receive"]), st.integers(0, 4)),
)


@given(n=st.integers(2, 5), actions=st.lists(ACTIONS, max_size=80))
def test_every_page_ends_showing_the_servers_text_with_every_acknowledged_edit(pages, tmp_path_factory, n, actions):
    net = Network(pages, tmp_path_factory.mktemp("collab") / "s.charli", n)
    for action in actions:
        net.step(action)
    net.settle()
    text = net.session.text
    for k in range(n):
        page = pages.ask(op="state", id=k)
        assert page["text"] == text, f"page {k + 1} shows other text than the server's"
        assert page["version"] == net.session.version and page["unconfirmed"] == 0 and page["inFlight"] == 0
    for token in net.acked:
        assert text.count(token) == 1, f"the acknowledged edit {token} is not in the text once"
    assert net.acked == set(net.made)      # nothing was refused for good here: every edit was acknowledged


def test_a_page_behind_rebases_its_edit_instead_of_losing_anothers(pages, tmp_path):
    """The issue's case: with `cube(1); cube(2);` page B changes 2 to 4, page A (not yet knowing) 1 to 3 and
    then 2 to 5; A's edits are rebased over B's, none lost, and both pages end with the server's text."""
    net = Network(pages, tmp_path / "s.charli", 2)
    # B (page 1) and A (page 0) insert at once; A inserts again before hearing of B's
    net.edit(1, "insert", 0.5, 1)
    net.edit(0, "insert", 0.2, 1)
    net.send(1)              # B's edit accepted
    net.send(0)              # A's refused as behind
    assert net.down[0][0] == {"type": "refused", "reason": "behind", "version": net.session.version}
    net.edit(0, "insert", 0.9, 1)
    net.settle()
    text = net.session.text
    assert all(text.count(t) == 1 for t in net.made) and net.acked == set(net.made)
    assert all(pages.ask(op="state", id=k)["text"] == text for k in range(2))
