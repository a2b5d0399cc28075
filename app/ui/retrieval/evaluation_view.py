"""The evaluation view: confusion heat map, per-class maximum F-measure, true-match distribution.

The max-F table shows, per query class, T (its database documents), the chance level (a random
ranking's expected max F) and the paper's protocol beside the settings validated on the database
actors (:mod:`app.state.retrieval.protocols`), with an extra row for equal class sizes.

Runs :func:`app.state.retrieval.evaluation.evaluate_actors` on the open library
of the window's :class:`~app.state.retrieval.model.RetrievalState` in a worker.  A click on a heat-map cell lists the
queries of that row's class and their hits of that column's class among the
top ten; choosing one plays the pair through the window's
:class:`~app.ui.retrieval.pair_player.PairPlayer` (:meth:`~app.ui.retrieval.pair_player.PairPlayer.play`),
which aligns it and shows it in the paired view.  Export writes the Fig. 4-like
PNG and the CSV tables.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QFileDialog, QGridLayout, QLabel, QLineEdit, QListWidget, QPushButton,
                               QSplitter, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.hdm05 import abbreviations
from app.core.retrieval.settings import SET_TITLES
from app.state.retrieval import evaluation as rev
from app.state.retrieval import search as rs
from app.state.retrieval.model import RetrievalState
from app.ui.retrieval.feature_box import feature_set_box
from app.ui.workers.tasks import TaskRunner


#: The max-F table's columns: (header, (protocol, feature set) or a per-class field).
F_COLUMNS = ([("class", "class"), ("T", "T"), ("chance", "chance")]
             + [(f"paper {SET_TITLES[fs]}", ("paper", fs)) for fs in FEATURE_SETS]
             + [(f"validated {SET_TITLES[fs]}", ("validated", fs)) for fs in FEATURE_SETS])


def f_table_rows(result: rev.EvaluationResult) -> list[list[str]]:
    """The max-F table's text: a row per query class, the average, and the average with equal class sizes."""
    sources = {"paper": result.evaluations, "validated": result.validated.test}
    equal = {"paper": result.equal, "validated": result.validated.equal}
    first = next(iter(result.evaluations.values()))
    rows = []
    for k, label in enumerate(first.query_classes_present):
        cells = [str(label), str(first.class_sizes[k]), f"{first.chance[k]:.2f}"]
        for _title, (protocol, fs) in F_COLUMNS[3:]:
            ev = sources[protocol].get(fs)
            where = np.flatnonzero(ev.query_classes_present == label) if ev is not None else []
            cells.append(f"{ev.class_max_f[where[0]]:.2f}" if len(where) else "")
        rows.append(cells)
    rows.append(["average", str(int(first.class_sizes.sum())), f"{first.mean_chance:.2f}"]
                + [f"{sources[p][fs].mean_max_f:.2f}" if fs in sources[p] else "" for _t, (p, fs) in F_COLUMNS[3:]])
    some = next(iter(result.equal.values()), None)
    if some is not None:
        rows.append([f"equal sizes (T = {some.size})", str(some.documents), f"{some.chance:.2f}"]
                    + [f"{equal[p][fs].mean_max_f:.2f}" if fs in equal[p] else "" for _t, (p, fs) in F_COLUMNS[3:]])
    return rows


class EvaluationView(QWidget):
    """Evaluation of the open library; ``cellPlayed`` when a listed pair was asked to play.

    Parameters
    ----------
    retrieval : RetrievalState
        Its open library is evaluated.
    player : PairPlayer or None
        Plays a listed pair (None: listing only).
    """

    cellPlayed = Signal()
    evaluated = Signal()

    def __init__(self, retrieval: RetrievalState, player=None, parent: QWidget | None = None):
        super().__init__(parent)
        self.retrieval, self.player = retrieval, player
        self.tasks = TaskRunner(self)
        self.result: rev.EvaluationResult | None = None
        self.pairs: list[tuple[int, int, int]] = []
        self.actors_edit = QLineEdit("mm, tr")
        self.actors_edit.setToolTip("Actors whose documents are the queries; the others are the database")
        self.run_button = QPushButton("Evaluate")
        self.run_button.clicked.connect(self.run)
        self.feature_box = feature_set_box()
        self.feature_box.currentIndexChanged.connect(lambda _i: self._draw())
        self.export_button = QPushButton("Export PNG + CSV…")
        self.export_button.clicked.connect(self.choose_export)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        self.heat = pg.PlotWidget(background="w", title="confusion, top 10 (rows: query class)")
        self.heat.setMinimumSize(200, 180)
        self.heat.invertY(True)
        self.heat_image = pg.ImageItem(axisOrder="row-major")
        self.heat_image.setColorMap(pg.ColorMap([0.0, 1.0], [(255, 255, 255), (20, 20, 20)]))  # dark = large, as Fig. 4
        self.heat.addItem(self.heat_image)
        self.heat.scene().sigMouseClicked.connect(self._on_heat_clicked)
        self.key = QLabel("")  # what the heat map's initials stand for
        self.key.setWordWrap(True)
        self.bars = pg.PlotWidget(background="w", title="true-match distribution")
        self.bars.setLabel("bottom", "true matches in the top 10")
        self.bars.setLabel("left", "queries")
        self.f_table = QTableWidget(0, len(F_COLUMNS))
        self.f_table.setHorizontalHeaderLabels([title for title, _ in F_COLUMNS])
        self.f_table.setToolTip("Averaged maximum F-measure per query class. paper: plain DTW on the raw features "
                                "(accumulated cost, no standardisation, no feedback); validated: the setting chosen "
                                "by leave-one-actor-out on the database actors, tested once on the query actors. "
                                "T: the class's database documents; chance: a random ranking's expected max F.")
        self.cell_list = QListWidget()
        self.cell_list.currentRowChanged.connect(self.play_listed)
        head = QGridLayout()  # two rows, so the view fits beside the docks on a 1280-pixel screen
        head.addWidget(QLabel("Query actors:"), 0, 0)
        head.addWidget(self.actors_edit, 0, 1)
        head.addWidget(self.run_button, 0, 2)
        head.addWidget(self.feature_box, 1, 0, 1, 2)
        head.addWidget(self.export_button, 1, 2)
        head.setColumnStretch(1, 1)
        side = QSplitter(Qt.Orientation.Vertical)  # distribution above the max-F table, beside the heat map
        side.addWidget(self.bars)
        side.addWidget(self.f_table)
        heat_box = QWidget()
        heat_layout = QVBoxLayout(heat_box)
        heat_layout.setContentsMargins(0, 0, 0, 0)
        heat_layout.addWidget(self.heat, 1)
        heat_layout.addWidget(self.key)
        top = QSplitter(Qt.Orientation.Horizontal)
        top.addWidget(heat_box)
        top.addWidget(side)
        top.setSizes([520, 420])
        split = QSplitter(Qt.Orientation.Vertical)
        split.addWidget(top)
        split.addWidget(self.cell_list)
        split.setSizes([640, 140])
        layout = QVBoxLayout(self)
        layout.addLayout(head)
        layout.addWidget(self.status)
        layout.addWidget(split, 1)

    @property
    def feature_set(self) -> str:
        return self.feature_box.currentData()

    def run(self) -> None:
        opened = self.retrieval.library
        if opened is None:
            self.status.setText("open or build a library first (retrieval panel)")
            return
        actors = self.actors_edit.text().replace(";", ",").split(",")
        self.status.setText("evaluating …")
        self.tasks.start(lambda task: rev.evaluate_actors(opened.collections, actors, progress=task.progress,
                                                          should_stop=task.should_stop), on_done=self._on_evaluated,
                         on_error=self.status.setText, what=str(opened.folder))

    def _on_evaluated(self, result: rev.EvaluationResult) -> None:
        self.result = result
        first = next(iter(result.evaluations.values()))
        self.codes = abbreviations([str(c) for c in first.classes])
        self.key.setText("Key: " + ", ".join(f"{code} = {name}" for name, code in self.codes.items()))
        validated = result.validated
        self.status.setText(
            f"{len(next(iter(result.queries.values())))} queries; mean max F, paper's protocol " + ", ".join(
                f"{fs} {ev.mean_max_f:.2f}" for fs, ev in result.evaluations.items())
            + ("; validated " + ", ".join(f"{fs} {ev.mean_max_f:.2f}" for fs, ev in validated.test.items())
               if validated.test else f"; {validated.note}")
            + f"; chance {first.mean_chance:.2f}")
        self._fill_f_table()
        self._draw()
        self.evaluated.emit()

    def _fill_f_table(self) -> None:
        rows = f_table_rows(self.result)
        self.f_table.setRowCount(len(rows))
        for r, cells in enumerate(rows):
            for c, text in enumerate(cells):
                self.f_table.setItem(r, c, QTableWidgetItem(text))
        self.f_table.resizeColumnsToContents()

    def _draw(self) -> None:
        if self.result is None or self.feature_set not in self.result.evaluations:
            return
        ev = self.result.evaluations[self.feature_set]
        rows = len(ev.query_classes_present)
        self.heat_image.setImage(ev.confusion[:rows], levels=(0.0, 1.0))
        labels = [self.codes[str(c)] for c in ev.classes]
        self.heat.getAxis("bottom").setTicks([[(k + 0.5, code) for k, code in enumerate(labels)]])
        self.heat.getAxis("left").setTicks([[(k + 0.5, code) for k, code in enumerate(labels[:rows])]])
        self.heat.enableAutoRange()  # keeps fitting when the dock is resized later
        self.bars.clear()
        counts = ev.true_match_distribution
        self.bars.addItem(pg.BarGraphItem(x=np.arange(len(counts)), height=counts, width=0.8, brush="#555"))

    def _on_heat_clicked(self, event) -> None:
        point = self.heat.getViewBox().mapSceneToView(event.scenePos())
        self.show_cell(int(np.floor(point.y())), int(np.floor(point.x())))

    def show_cell(self, row: int, column: int) -> None:
        """List the queries of class ``row`` and their top-ten hits of class ``column``."""
        if self.result is None:
            return
        ev = self.result.evaluations[self.feature_set]
        if not (0 <= row < len(ev.query_classes_present) and 0 <= column < len(ev.classes)):
            return
        records = self.result.collections[self.feature_set].records
        self.pairs = self.result.cell(self.feature_set, row, column)
        self.cell_list.blockSignals(True)
        self.cell_list.clear()
        for q, d, rank in self.pairs:
            self.cell_list.addItem(f"{records[q].name} → #{rank} {records[d].name}")
        self.cell_list.blockSignals(False)
        self.status.setText(f"{ev.classes[row]} → {ev.classes[column]}: {len(self.pairs)} hits; "
                            "choose one to play it")

    def play_listed(self, index: int) -> None:
        """Play pair ``index`` of the listed cell in the paired view."""
        if not 0 <= index < len(self.pairs) or self.player is None:
            return
        q, d, _rank = self.pairs[index]
        collection = self.result.collections[self.feature_set]
        query = rs.Query(collection.records[q].path, None, 0, {self.feature_set: collection.sequences[q]}, {})
        self.player.play(query, collection.records[d], collection.sequences[d], self.feature_set)
        self.cellPlayed.emit()

    def choose_export(self) -> None:
        if self.result is None:
            return
        folder = QFileDialog.getExistingDirectory(self, "Folder for the evaluation PNG and CSV files")
        if folder:
            self.export_to(folder)

    def export_to(self, folder) -> list:
        written = rev.export(self.result, Path(folder) / "evaluation.png", Path(folder))
        self.status.setText(f"wrote {len(written)} files to {folder}")
        return written

    def shutdown(self) -> None:
        self.tasks.shutdown()
