"""The feature-set chooser shared by the retrieval panel and the evaluation view.

One combo box of the library's feature sets (v_a, v_â, v_ĝ), labelled as the rest of the window labels
them; the item data is the set's key (``"a"``, ``"ahat"``, ``"ghat"``).
"""

from __future__ import annotations

from PySide6.QtWidgets import QComboBox

from app.core.features.sets import FEATURE_SETS
from app.state.retrieval import search as rs


def feature_set_box(current: str | None = None) -> QComboBox:
    """A combo box of :data:`FEATURE_SETS`, on ``current`` when it is one of them (else the first).

    Long labels elide at ten characters so the panel that holds it keeps its width.
    """
    box = QComboBox()
    box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
    box.setMinimumContentsLength(10)
    for fs in FEATURE_SETS:
        box.addItem(rs.FEATURE_LABELS.get(fs, fs), fs)
    if current in FEATURE_SETS:
        box.setCurrentIndex(list(FEATURE_SETS).index(current))
    return box
