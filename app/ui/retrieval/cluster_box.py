"""Where the retrieval panel searches (one process, a LocalCluster, a scheduler), with progress and Cancel.

:class:`ClusterBox` is composed into the retrieval panel.  It holds the user's
:class:`~app.state.retrieval.cluster.ClusterChoice` and the
:class:`~app.state.retrieval.cluster.ClusterConnection` kept to it, connects
off the GUI thread when the choice changes (its own task runner: "connecting
to tcp://…"), and builds the panel's search tasks (:meth:`searcher`): the
service's :func:`~app.state.retrieval.service.search` with the choice's
options and the connection -- the search the command line runs with
``--scheduler`` / ``--distributed``, not a copy of it.  While the panel's
search runner works it shows that runner's progress (the shards loaded, the
shards answered) and a Cancel that stops the task; on a cluster the service
then cancels the shards' tasks (:meth:`app.io.cluster.shards.ResidentLibrary._run`).
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QGridLayout, QLabel, QProgressBar, QPushButton, QWidget

from app.state.retrieval.cluster import ClusterChoice, ClusterConnection
from app.state.retrieval.service import search
from app.ui.workers.tasks import TaskRunner


class ClusterBox(QWidget):
    """"Search on: …" with Change…, and a progress bar with Cancel while a search or a connection runs.

    Parameters
    ----------
    search_tasks : TaskRunner
        The panel's search runner: its progress is shown, Cancel cancels its task.

    Signals
    -------
    choiceChanged(str)
        The new choice as its settings line (:meth:`ClusterChoice.text`).
    status(str)
        A line for the panel's status (connected, cannot connect, cancelled).
    """

    choiceChanged = Signal(str)
    status = Signal(str)

    def __init__(self, search_tasks: TaskRunner, parent: QWidget | None = None):
        super().__init__(parent)
        self.search_tasks = search_tasks
        self.connect_tasks = TaskRunner(self)
        self.choice, self.connection = ClusterChoice(), None
        self.label = QLabel()
        self.label.setWordWrap(True)
        self.change_button = QPushButton("Change…")
        self.change_button.setToolTip("Search in this process, on a dask LocalCluster, or on a scheduler's workers "
                                      "(the library's shards stay loaded on the workers)")
        self.change_button.clicked.connect(self.choose)
        self.progress = QProgressBar()
        self.progress.setTextVisible(True)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("Stop the search (on a cluster: its tasks are cancelled on the workers)")
        self.cancel_button.clicked.connect(self.cancel)
        layout = QGridLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(QLabel("Search on:"), 0, 0)
        layout.addWidget(self.label, 0, 1)
        layout.addWidget(self.change_button, 0, 2)
        layout.addWidget(self.progress, 1, 0, 1, 2)
        layout.addWidget(self.cancel_button, 1, 2)
        layout.setColumnStretch(1, 1)
        for runner in (search_tasks, self.connect_tasks):
            runner.progress.connect(self._on_progress)
            runner.busyChanged.connect(lambda _busy: self._show_busy())
        self._show_busy()

    # -- the choice ---------------------------------------------------------------------------------
    def choose(self) -> None:
        """Ask where to search (a dialog); a new choice is connected to at once."""
        from app.ui.retrieval.cluster_dialog import ClusterDialog

        dialog = ClusterDialog(self.choice, self.window())
        if dialog.exec():
            self.set_choice(dialog.choice())

    def set_choice(self, choice: ClusterChoice, connect: bool = True) -> None:
        """Search on ``choice`` from now on (a running search is cancelled); connect now unless told not to
        (a remembered choice connects at its first search)."""
        if choice.problem():
            self.status.emit(choice.problem())
            return
        old = self.connection if choice != self.choice else None
        if choice != self.choice:
            self.search_tasks.cancel()
            self.choice = choice
            self.connection = ClusterConnection(choice) if choice.sharded else None
            self.choiceChanged.emit(choice.text())
        connection = self.connection
        if old is None and not (connect and connection is not None):
            self._show_choice()
            return

        def work(state):
            if old is not None:
                old.close()  # a LocalCluster takes a moment to shut down: not on the GUI thread
            if connect and connection is not None:
                connection.connect(state.progress)
            return connection

        self.connect_tasks.start(work, what=choice.describe(), on_done=self._on_connected, on_error=self.status.emit)
        self._show_choice()

    def _on_connected(self, connection) -> None:
        if connection is not None:
            self.status.emit(f"connected to {connection.choice.describe()} "
                             f"({len(connection.client.scheduler_info().get('workers', {}))} workers)")

    def _show_choice(self) -> None:
        """The choice, and whether it is connected (a search connects when it is not)."""
        connection = self.connection
        note = ("" if connection is None or connection.connected else
                " (connecting …)" if self.connect_tasks.running else " (not connected: connects at the next search)")
        self.label.setText(self.choice.describe() + note)

    # -- searches -------------------------------------------------------------------------------------
    def searcher(self, description, collection, options, rate: float, query):
        """The task ``fn(state)`` that searches ``collection`` with ``options`` where the user chose."""
        options, connection = self.choice.options(options), self.connection

        def run(state):
            return search(description, collection, options, rate, query, cluster=connection,
                          progress=state.progress, should_stop=state.should_stop)
        return run

    def cancel(self) -> None:
        """Stop the running search (and a connection under way); the panel is told in one line."""
        running = self.search_tasks.running or self.connect_tasks.running
        self.search_tasks.cancel()
        self.connect_tasks.cancel()
        if running:
            self._on_progress(0, 0, "cancelling …")
            self.status.emit(f"search on {self.choice.describe()} cancelled")
        self._show_busy()

    def _on_progress(self, done: int, total: int, message: str) -> None:
        self.progress.setRange(0, max(total, 0))
        self.progress.setValue(done if total else 0)
        self.progress.setFormat(message or "%v/%m")
        self.progress.setToolTip(message)

    def _show_busy(self) -> None:
        busy = self.search_tasks.busy or self.connect_tasks.busy  # a cancelled task may still be finishing
        if busy and self.progress.isHidden():
            self._on_progress(0, 0, "searching …")
        self.progress.setVisible(busy)
        self.cancel_button.setVisible(busy)
        self._show_choice()

    def shutdown(self) -> None:
        """Join the connection task and disconnect (a LocalCluster is stopped); after the search runner's."""
        self.connect_tasks.shutdown()
        if self.connection is not None:
            self.connection.close()
