"""The library part of the retrieval panel: open a library or build one from a folder.

:class:`LibraryBox` holds the library label, the open/build buttons, the
progress bar with **Cancel** and the list of files that could not be read.
Opening or building runs in its own :class:`~app.ui.workers.tasks.TaskRunner` (a
search never cancels a build); a cancelled build's result is dropped, what the
index wrote so far is kept.  The box emits ``opened(OpenLibrary)`` when a
library is ready and ``failed(message)`` when it could not be read; the query
and ranking part (:mod:`app.ui.retrieval.panel`) listens.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QFileDialog, QHBoxLayout, QLabel, QListWidget, QProgressBar, QPushButton, QVBoxLayout, \
    QWidget

from app.state.retrieval import search as rs
from app.ui.workers.tasks import TaskRunner


def choose_new_or_existing_folder(parent: QWidget, title: str, start: str = "") -> str:
    """A folder the user picks or names (a new name is created by the build, in its worker); "" if cancelled.

    ``QFileDialog.getExistingDirectory`` refuses a name that does not exist yet ("Directory not found").
    """
    dialog = QFileDialog(parent, title, start)
    dialog.setFileMode(QFileDialog.FileMode.AnyFile)  # a typed new name is accepted
    dialog.setAcceptMode(QFileDialog.AcceptMode.AcceptSave)
    dialog.setOption(QFileDialog.Option.ShowDirsOnly, True)
    dialog.setOption(QFileDialog.Option.DontUseNativeDialog, True)  # the native one cannot name a new folder
    dialog.setOption(QFileDialog.Option.DontConfirmOverwrite, True)  # an existing library is updated, not lost
    dialog.setLabelText(QFileDialog.DialogLabel.Accept, "Choose")
    return dialog.selectedFiles()[0] if dialog.exec() and dialog.selectedFiles() else ""


class LibraryBox(QWidget):
    """Open/build a motion library in the background; ``opened`` carries the prepared library."""

    opened = Signal(object)
    failed = Signal(str)

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.tasks = TaskRunner(self)
        self.library: rs.OpenLibrary | None = None
        self.last_folder = ""  # where the folder dialogs start (the window keeps it in its settings)
        self.label = QLabel("no library open")
        self.label.setWordWrap(True)
        open_button, build_button = QPushButton("Open library…"), QPushButton("Build from folder…")
        open_button.clicked.connect(self.choose_library)
        build_button.clicked.connect(self.choose_build)
        self.progress = QProgressBar()
        self.progress.setFormat("")
        # shown only while something runs: an idle empty bar read as a text field to fill in; its place is kept
        # so that the panel does not jump when it appears
        policy = self.progress.sizePolicy()
        policy.setRetainSizeWhenHidden(True)
        self.progress.setSizePolicy(policy)
        self.progress.setVisible(False)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel_build)
        self.progress_text = QLabel("")
        self.progress_text.setWordWrap(True)
        self.failures = QListWidget()
        self.failures.setMaximumHeight(80)
        self.failures.setVisible(False)
        row = QHBoxLayout()
        row.addWidget(open_button)
        row.addWidget(build_button)
        bar = QHBoxLayout()
        bar.addWidget(self.progress, 1)
        bar.addWidget(self.cancel_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.label)
        layout.addLayout(row)
        layout.addLayout(bar)
        layout.addWidget(self.progress_text)
        layout.addWidget(self.failures)
        self.tasks.progress.connect(self._on_progress)
        self.tasks.busyChanged.connect(self.cancel_button.setEnabled)

    def choose_library(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Open a motion library", self.last_folder)
        if folder:
            self.open_library(folder)

    def choose_build(self) -> None:
        root = QFileDialog.getExistingDirectory(self, "Folder of motion files to index", self.last_folder)
        if root:
            out = choose_new_or_existing_folder(self, "Folder for the library (new or existing)",
                                                str(Path(root).parent))
            if out:
                self.build_library(root, out)

    def open_library(self, folder) -> None:
        """Read the library ``folder`` and prepare its feature sets (in the background)."""
        self._start(lambda task: rs.open_library(folder, task.progress), what=str(folder))

    def build_library(self, root, out) -> None:
        """Index ``root`` into ``out`` in the background (cancel keeps what was indexed)."""
        self._start(lambda task: rs.build_library(root, out, task.progress, task.should_stop), what=str(root))

    def _start(self, fn, what: str) -> None:
        self.progress.setVisible(True)
        self.progress.setRange(0, 0)  # busy until the first progress report says how many
        self.progress.setFormat("%v / %m")
        self.progress_text.setText(f"reading {what} …")
        self.tasks.start(fn, on_done=self._on_opened, on_error=self._on_failed, what=what)

    def cancel_build(self) -> None:
        self.tasks.cancel()
        self._idle_bar()
        self.progress_text.setText("cancelled; what was indexed so far is kept")

    def _on_progress(self, done: int, total: int, message: str) -> None:
        self.progress.setRange(0, max(total, 1))
        self.progress.setValue(done)
        self.progress_text.setText(message)

    def _on_opened(self, library: rs.OpenLibrary) -> None:
        self.library = library
        self.last_folder = str(Path(library.folder).parent)
        docs = library.library.documents
        self.label.setText(f"{library.folder}: {len(docs)} documents at {library.library.rate:g} Hz")
        self.progress_text.setText(library.report.summary() if library.report else "library open")
        self._idle_bar()
        self.failures.clear()
        for path, problem in sorted(library.failures.items()):
            self.failures.addItem(f"{Path(path).name}: {problem}")
        self.failures.setVisible(bool(library.failures))
        self.opened.emit(library)

    def _on_failed(self, message: str) -> None:
        self._idle_bar()
        self.failed.emit(message)

    def _idle_bar(self) -> None:
        """Not busy any more: no bar (and no "1 / 1" left over from the last step)."""
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.progress.setFormat("")
        self.progress.setVisible(False)

    def shutdown(self) -> None:
        self.tasks.shutdown()
