"""The calibration view: time offset, per-unit mounting and held-out agreement of the real units.

The same protocol and numbers as ``xmodal align`` (:func:`app.state.calibration.calibrate_overlay`
→ :func:`app.core.calibration.align_recordings`): the user picks where the
settings come from -- two folds of the score window, a fit window (typed, or
the range shown on the plots: the window's plots-range model,
:class:`~app.state.time_range.TimeRange`, which the plots panel keeps), the stillest second of the take (a static pose)
or a separate calibration trial -- and sees the agreement on the frames that
were not fitted: RMS Δθ/Δφ beside the naive baseline, the mounting (angle and
axis), the non-rigid residual, acceleration correlation and rate-of-turn RMS.
The work runs off the GUI thread (:class:`~app.ui.workers.tasks.TaskRunner`).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtWidgets import (QCheckBox, QComboBox, QDoubleSpinBox, QFormLayout, QHBoxLayout, QHeaderView,
                               QLabel, QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from app.core.alignment import apply_mounting

from app.state.calibration import CALIBRATION_TRIAL, FIT_WINDOW, FOLDS, STATIC_POSE, calibrate_overlay
from app.state.time_range import TimeRange
from app.ui.session import Session
from app.ui.workers.tasks import TaskRunner

MODES = ((FOLDS, "two folds of the score window"), (FIT_WINDOW, "fit window"),
         (STATIC_POSE, "static pose (stillest second)"), (CALIBRATION_TRIAL, "calibration trial"))
RATES = (("ĝ only", False), ("ĝ and rates of turn", True), ("ĝ and agreeing rates", "agreeing"))
# Two-line headers and one number per cell, so the table fits the plots' dock at 1280x720 without
# scrolling (issue 24, point 6: nine one-line columns needed ~840 px); every cell's tooltip says what it
# is in full, with what the cell leaves out (the mounting's axis, r(a) per axis): the numbers of `xmodal align`.
COLUMNS = ("unit", "Δθ\n°", "Δφ\n°", "baseline\nΔθ/Δφ °", "mounting °\n(folds apart)", "non-\nrigid °",
           "r(a)\nmin", "ω RMS\nrad/s")
MEANINGS = ("unit", "held-out RMS Δθ (pitch), degrees", "held-out RMS Δφ (roll), degrees",
            "naive baseline: RMS Δθ/Δφ after removing a constant offset, degrees",
            "mounting angle, degrees (how far the two folds' mountings lie apart), about the axis",
            "non-rigid residual, degrees", "correlation of the accelerations, the lowest of x y z",
            "rate-of-turn RMS difference, rad/s (relative to the virtual sensor's)")


HINTS = ("Open a mocap take and its Xsens units, then Calibrate.",
         "Open the take's Xsens units (File ▸ Open measured), then Calibrate.",
         "Take and units are open: choose the windows, then Calibrate.")


def worse_than_baseline(result) -> list[str]:
    """One line per unit whose calibrated Δθ/Δφ is worse than its baseline, saying why that can be."""
    lines = []
    for r in result.sensors:  # both to 2 decimals: "2.07 is worse than 2.1" read as a contradiction
        if r.rms_pitch_deg > r.baseline_pitch_deg or r.rms_roll_deg > r.baseline_roll_deg:
            why = (f"{r.name.replace('_', ' ')}: calibrated {r.rms_pitch_deg:.2f}/{r.rms_roll_deg:.2f}° is worse than "
                   f"its baseline {r.baseline_pitch_deg:.2f}/{r.baseline_roll_deg:.2f}° (Δθ/Δφ RMS, degrees): the "
                   "baseline removes a constant offset fitted on the scored frames themselves, the calibration "
                   "a mounting fitted on the fit window and scored on other frames")
            if np.isfinite(r.spread_deg) and r.spread_deg >= 1.0:
                why += f"; this unit's mounting moves {r.spread_deg:.1f}° over the take (not rigid)"
            lines.append(why + ".")
    return lines


def _seconds() -> QDoubleSpinBox:
    box = QDoubleSpinBox()
    box.setRange(0.0, 1e5)
    box.setDecimals(2)
    box.setSuffix(" s")
    return box


class CalibrationPanel(QWidget):
    """Calibrate the shown overlay against the document's virtual sensors; ``calibrated(result)`` after.

    ``plots_range`` is the time range the plots show (seconds), kept by the plots panel; None: no plots.
    """

    calibrated = Signal(object)

    def __init__(self, session: Session, plots_range: TimeRange | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.session, self.plots_range = session, plots_range
        self.calibration_trial = None  # (real, virtual) of a separate trial, set by choose_trial
        self.result = None
        self.errors: list[str] = []
        self.tasks = TaskRunner(self)
        self.mode_box = QComboBox()
        self.mode_box.addItems([label for _, label in MODES])
        self.rates_box = QComboBox()
        self.rates_box.addItems([label for label, _ in RATES])
        self.fit_start, self.fit_end, self.score_start, self.score_end = (_seconds() for _ in range(4))
        self.plots_button = QPushButton("Fit window = range shown on the plots")
        self.plots_button.clicked.connect(self.fit_to_plots)
        self.trial_label = QLabel("no calibration trial")
        self.mounted_box = QCheckBox("draw the units in the virtual sensors' frames (mounting removed)")
        self.mounted_box.setChecked(True)
        self._mounted = None  # (overlay recording with mountings removed, the recording as read)
        self.run_button = QPushButton("Calibrate")
        self.run_button.clicked.connect(self.run)
        self.summary = QLabel(HINTS[0])
        self.summary.setWordWrap(True)
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        for col, meaning in enumerate(MEANINGS):
            self.table.horizontalHeaderItem(col).setToolTip(meaning)
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        form = QFormLayout()
        form.addRow("settings from", self.mode_box)
        form.addRow("mounting on", self.rates_box)
        form.addRow("fit window", self._pair(self.fit_start, self.fit_end))
        form.addRow("", self.plots_button)
        form.addRow("score window", self._pair(self.score_start, self.score_end))
        form.addRow("calibration trial", self.trial_label)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.mounted_box)
        layout.addWidget(self.run_button)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        session.motionChanged.connect(self._on_motion)
        session.measuredChanged.connect(self._say_what_is_missing)
        self._on_motion()

    @staticmethod
    def _pair(first: QWidget, second: QWidget) -> QWidget:
        holder = QWidget()
        row = QHBoxLayout(holder)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(first)
        row.addWidget(QLabel("to"))
        row.addWidget(second)
        return holder

    # -- choices ---------------------------------------------------------------------------------
    def _on_motion(self) -> None:
        duration = self.session.n_frames / self.session.rate if self.session.document else 0.0
        for box in (self.fit_start, self.fit_end, self.score_start, self.score_end):
            box.setMaximum(max(duration, 0.01))
        self.score_start.setValue(0.0)
        self.score_end.setValue(duration)
        self.fit_start.setValue(0.0)
        self.fit_end.setValue(duration / 2)
        self._say_what_is_missing()

    def _say_what_is_missing(self) -> None:
        """The hint names what is still to open; with both open it says what to do next."""
        if self.summary.text() and not self.summary.text().startswith(HINTS):
            return  # a result or an error is shown: keep it
        doc, overlay = self.session.document, self.session.overlay
        if doc is None or doc.is_inertial:
            self.summary.setText(HINTS[0])
        elif overlay is None:
            self.summary.setText(HINTS[1])
        else:
            self.summary.setText(HINTS[2])

    def set_mode(self, mode: str) -> None:
        self.mode_box.setCurrentIndex([m for m, _ in MODES].index(mode))

    def set_rates(self, index: int) -> None:
        self.rates_box.setCurrentIndex(index)

    def set_windows(self, score_s=None, fit_s=None) -> None:
        """Score and fit windows in seconds from the start of the take."""
        if score_s is not None:
            self.score_start.setValue(score_s[0])
            self.score_end.setValue(score_s[1])
        if fit_s is not None:
            self.fit_start.setValue(fit_s[0])
            self.fit_end.setValue(fit_s[1])

    def fit_to_plots(self) -> None:
        """Use the time range the plots show (zoom them onto the stretch to fit on)."""
        if self.plots_range is None or self.plots_range.span is None:
            return
        start, end = self.plots_range.span
        self.set_windows(fit_s=(max(0.0, start), end))
        self.set_mode(FIT_WINDOW)

    def set_calibration_trial(self, real, virtual, label: str) -> None:
        self.calibration_trial = (real, virtual)
        self.trial_label.setText(label)
        self.set_mode(CALIBRATION_TRIAL)

    # -- running ---------------------------------------------------------------------------------
    def run(self) -> None:
        doc, overlay = self.session.document, self.session.overlay
        if doc is None or doc.sensors is None or overlay is None:
            self._fail("open a mocap take with virtual sensors and its Xsens units beside it first")
            return
        mode = MODES[self.mode_box.currentIndex()][0]
        recording = self.recording_as_read()
        real = recording.select([n for n in recording.names if n in doc.sensor_names])
        kwargs = dict(mode=mode, score_s=(self.score_start.value(), self.score_end.value()),
                      fit_s=(self.fit_start.value(), self.fit_end.value()), calibration=self.calibration_trial,
                      with_rates=RATES[self.rates_box.currentIndex()][1])
        self.summary.setText("calibrating…")
        self.run_button.setEnabled(False)
        self.tasks.start(lambda _state: calibrate_overlay(real, doc.sensors, **kwargs), on_done=self._show,
                         on_error=self._fail, what=str(doc.path))

    def _fail(self, message: str) -> None:
        self.errors.append(message)
        self.run_button.setEnabled(True)
        self.summary.setText(message)

    def _show(self, result) -> None:
        self.result = result
        self.run_button.setEnabled(True)
        offsets = ", ".join(f"{f.offset_s * 1000:.1f} ms" for f in result.folds)
        self.summary.setText("\n".join([f"Time offset {offsets} (a real sample at t belongs to mocap time t + "
                                        f"offset). {result.protocol[0].upper()}{result.protocol[1:]}."]
                                       + worse_than_baseline(result)))
        self.table.setRowCount(len(result.sensors))
        for row, r in enumerate(result.sensors):
            name = r.name.replace("_", " ")
            change = f" ({r.mounting_change_deg:.1f})" if np.isfinite(r.mounting_change_deg) else ""
            axis = " ".join(f"{v:+.1f}" for v in r.mounting_axis)
            correlations = " ".join(f"{c:.2f}" for c in r.acc_correlation)
            lowest = np.nanmin(r.acc_correlation) if np.isfinite(r.acc_correlation).any() else np.nan
            cells = (name, f"{r.rms_pitch_deg:.2f}", f"{r.rms_roll_deg:.2f}",
                     f"{r.baseline_pitch_deg:.2f}/{r.baseline_roll_deg:.2f}", f"{r.mounting_deg:.1f}{change}",
                     f"{r.spread_deg:.1f}", f"{lowest:.2f}", f"{r.gyr_rms:.2f} ({r.gyr_relative:.0%})")
            full = dict(enumerate(cells)) | {4: f"{cells[4]} about {axis}", 6: f"x y z {correlations}"}
            for col, text in enumerate(cells):
                item = QTableWidgetItem(text)
                item.setToolTip(f"{name}: {MEANINGS[col]}: {full[col]}" if col else name)
                self.table.setItem(row, col, item)
        if self.mounted_box.isChecked() and result.mountings:
            self.draw_mounted(result)
        self.calibrated.emit(result)

    def recording_as_read(self):
        """The overlay's recording before this view removed mountings from it."""
        recording = self.session.overlay.recording
        if self._mounted is not None and recording is self._mounted[0]:
            return self._mounted[1]
        return recording

    def draw_mounted(self, result) -> None:
        """Show the overlay with each unit's mounting (of the first fit) removed and the fitted offset,
        so the plots compare like with like."""
        raw = self.recording_as_read()
        tracks = [apply_mounting(t, result.mountings[t.name]) if t.name in result.mountings else t
                  for t in raw.sensors]
        mounted = type(raw)(tuple(tracks), raw.rate, raw.provenance.derived(mountings_removed=True))
        self._mounted = (mounted, raw)
        self.session.set_measured(mounted, result.offset_s)

    def rows(self) -> list[list[str]]:
        """The table's texts (for tests and exports)."""
        return [[self.table.item(r, c).text() for c in range(self.table.columnCount())]
                for r in range(self.table.rowCount())]

    def shutdown(self) -> None:
        self.tasks.shutdown()
