"""Retrieval ▸ Search on a cluster…: one process, a LocalCluster of N workers, or a scheduler address."""

from __future__ import annotations

from PySide6.QtWidgets import (QButtonGroup, QDialog, QDialogButtonBox, QGridLayout, QLabel, QLineEdit,
                               QRadioButton, QSpinBox, QWidget)

from app.state.retrieval.cluster import DEFAULT_WORKERS, ClusterChoice


class ClusterDialog(QDialog):
    """Asks where to search; OK only with a usable choice (:meth:`ClusterChoice.problem` says why not)."""

    def __init__(self, choice: ClusterChoice, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("Search on a cluster")
        self.buttons = {kind: QRadioButton(text) for kind, text in (
            ("local", "One process (this window)"), ("localcluster", "A dask LocalCluster of"),
            ("scheduler", "The workers of the dask scheduler at"))}
        group = QButtonGroup(self)
        for button in self.buttons.values():
            group.addButton(button)
            button.toggled.connect(lambda _on: self._check())
        self.workers = QSpinBox()
        self.workers.setRange(1, 64)
        self.workers.setSuffix(" workers")
        self.workers.setValue(choice.workers if choice.kind == "localcluster" else DEFAULT_WORKERS)
        self.address = QLineEdit(choice.address)
        self.address.setPlaceholderText("tcp://host:8786")
        self.address.textChanged.connect(lambda _t: self._check())
        self.problem = QLabel("")
        self.problem.setWordWrap(True)
        self.box = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.box.accepted.connect(self.accept)
        self.box.rejected.connect(self.reject)
        hint = QLabel("The library's shards are loaded once on the workers and kept; every worker must read the "
                      "library folder at the same path. Start a scheduler with `dask scheduler` and workers with "
                      "`dask worker tcp://HOST:8786 --nthreads 1`.")
        hint.setWordWrap(True)
        layout = QGridLayout(self)
        layout.addWidget(self.buttons["local"], 0, 0, 1, 2)
        layout.addWidget(self.buttons["localcluster"], 1, 0)
        layout.addWidget(self.workers, 1, 1)
        layout.addWidget(self.buttons["scheduler"], 2, 0)
        layout.addWidget(self.address, 2, 1)
        layout.addWidget(hint, 3, 0, 1, 2)
        layout.addWidget(self.problem, 4, 0, 1, 2)
        layout.addWidget(self.box, 5, 0, 1, 2)
        self.buttons[choice.kind].setChecked(True)
        self._check()

    def choice(self) -> ClusterChoice:
        kind = next(k for k, button in self.buttons.items() if button.isChecked())
        workers = self.workers.value() if kind == "localcluster" else DEFAULT_WORKERS
        return ClusterChoice(kind, workers, self.address.text().strip() if kind == "scheduler" else "")

    def _check(self) -> None:
        if not any(b.isChecked() for b in self.buttons.values()):
            return
        problem = self.choice().problem()
        self.problem.setText(problem or "")
        self.box.button(QDialogButtonBox.StandardButton.Ok).setEnabled(problem is None)
