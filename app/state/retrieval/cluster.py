"""Where the window searches: one process, a dask LocalCluster, or a scheduler; and the connection kept to it.

:class:`ClusterChoice` is the user's choice (what the window remembers, as one
line of text: ``local``, ``localcluster:2``, ``tcp://host:8786``) and the
:class:`~app.state.retrieval.service.SearchOptions` it means -- the same
options ``xmodal query --distributed --workers N`` / ``--scheduler ADDR``
makes.  :class:`ClusterConnection` keeps the client and the
:class:`~app.io.cluster.shards.ResidentLibrary` of each library searched, so the
shards load once per session and a search sends only the query; it is made and
used off the GUI thread (its methods block) and is Qt-free.
"""

from __future__ import annotations

import re
import threading
from dataclasses import dataclass, replace

KINDS = ("local", "localcluster", "scheduler")
#: A scheduler address: protocol, host, port.
ADDRESS = re.compile(r"^(tcp|tls|ws|wss)://[^\s/:]+:\d{1,5}$")
DEFAULT_WORKERS = 2


@dataclass(frozen=True)
class ClusterChoice:
    """Search on one process (``kind="local"``), a LocalCluster of ``workers`` single-thread worker
    processes (``"localcluster"``), or the workers of the scheduler at ``address`` (``"scheduler"``)."""

    kind: str = "local"
    workers: int = DEFAULT_WORKERS
    address: str = ""

    @property
    def sharded(self) -> bool:
        return self.kind != "local"

    def problem(self) -> str | None:
        """Why this choice cannot be used (one line), or None."""
        if self.kind not in KINDS:
            return f"unknown cluster kind {self.kind!r}: choose one of {', '.join(KINDS)}"
        if self.kind == "localcluster" and not 1 <= self.workers <= 64:
            return f"a LocalCluster needs 1 to 64 workers, not {self.workers}"
        if self.kind == "scheduler" and not ADDRESS.match(self.address):
            return f"{self.address or 'an empty address'!r} is not a scheduler address (tcp://host:port)"
        return None

    def describe(self) -> str:
        if self.kind == "localcluster":
            return f"a LocalCluster of {self.workers} worker{'s' * (self.workers != 1)}"
        return self.address if self.kind == "scheduler" else "one process"

    def text(self) -> str:
        """The line the settings keep (:meth:`parse` reads it back)."""
        return {"local": "local", "localcluster": f"localcluster:{self.workers}"}.get(self.kind, self.address)

    @classmethod
    def parse(cls, text: str) -> ClusterChoice:
        """The choice of :meth:`text`'s line; one process for anything unreadable (a hand-edited setting)."""
        text = str(text or "").strip()
        if text.startswith("localcluster:") and text.split(":", 1)[1].isdigit():
            choice = cls("localcluster", int(text.split(":", 1)[1]))
        elif "://" in text:
            choice = cls("scheduler", address=text)
        else:
            choice = cls()
        return choice if choice.problem() is None else cls()

    def options(self, options):
        """``options`` (SearchOptions) searching where this choice says."""
        if self.kind == "localcluster":
            return replace(options, distributed=True, workers=self.workers, scheduler=None)
        if self.kind == "scheduler":
            return replace(options, scheduler=self.address, distributed=False, workers=None)
        return replace(options, scheduler=None, distributed=False, workers=None)


class ClusterConnection:
    """The client of one :class:`ClusterChoice` (connected on first use) and the resident libraries on it.

    Thread-safe: the window's connection task and its search tasks may call it at once; the second
    waits for the first's connection.
    """

    def __init__(self, choice: ClusterChoice):
        self.choice = choice
        self.client = None
        self._close = None  # closes the client (and its LocalCluster)
        self._libraries: dict[tuple, tuple] = {}  # (folder, feature set) -> (ResidentLibrary, kinds loaded)
        self._lock = threading.RLock()

    @property
    def connected(self) -> bool:
        return self.client is not None

    def connect(self, progress=None):
        """The client, connected now if it is not (a LocalCluster is started); raises MotionFileError with
        one line when the scheduler cannot be reached."""
        from app.io.cluster.ranking import open_client

        with self._lock:
            if self.client is None:
                if progress is not None:
                    progress(0, 0, f"connecting to {self.choice.describe()} …")
                scheduler = self.choice.address if self.choice.kind == "scheduler" else None
                workers = self.choice.workers if self.choice.kind == "localcluster" else None
                self.client, self._close = open_client(scheduler, workers=workers)
            return self.client

    def shards(self, folder, feature_set: str, kind: str, progress=None, should_stop=None):
        """The :class:`~app.io.cluster.shards.ResidentLibrary` of ``feature_set`` in ``folder``, its shards
        loaded with the layout ``kind`` ("excerpts" or "ranking") the first time (``progress`` told)."""
        from app.io.cluster.shards import ResidentLibrary

        with self._lock:
            client = self.connect(progress)
            key = (str(folder), feature_set)
            library, loaded = self._libraries.get(key, (None, frozenset()))
            if library is None:
                library = ResidentLibrary(client, folder, feature_set)
            if kind not in loaded:
                def shards_loaded(done, total):
                    if progress is not None:
                        progress(done, total, f"loading shards on {self.choice.describe()}: {done}/{total} …")
                library.load((kind,), progress=shards_loaded, should_stop=should_stop)
                loaded = loaded | {kind}
            self._libraries[key] = (library, loaded)
            return library

    def close(self) -> None:
        """Disconnect (a LocalCluster is shut down); the next use connects again."""
        with self._lock:
            close, self._close, self.client = self._close, None, None
            self._libraries.clear()
        if close is not None:
            close()
