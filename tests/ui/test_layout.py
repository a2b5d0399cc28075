"""Issue 12, point 1: every workspace fits 1280x720 with nothing overlapping and no plot squeezed to its axes;
paired playback and the evaluation open inside the layout without resizing the window; the minimum size is at
most 1024x640; each workspace's arrangement is remembered."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QRect
from PySide6.QtWidgets import QAbstractButton, QComboBox, QDockWidget, QSlider

from app.ui.window.workspaces import WORKSPACES

pytestmark = pytest.mark.gui

MIN_PLOT_HEIGHT_PX = 70  # a plot shorter than this shows its axes and little else


def _shown_docks(window) -> list[QDockWidget]:
    return [dock for dock in window.findChildren(QDockWidget) if dock.isVisible() and not dock.visibleRegion().isEmpty()]


def _rect_in_window(window, widget) -> QRect:
    return QRect(widget.mapTo(window, widget.rect().topLeft()), widget.size())


def _check_layout(window) -> None:
    frames = [_rect_in_window(window, window.centralWidget())] + [_rect_in_window(window, d) for d in _shown_docks(window)]
    for i, a in enumerate(frames):
        for b in frames[i + 1:]:
            assert not a.intersects(b), (a, b)  # nothing overlaps: dock over dock, dock over the 3D view
    inside = window.rect()
    for kind in (QAbstractButton, QComboBox, QSlider):
        for control in window.findChildren(kind):
            if control.isVisible() and not control.visibleRegion().isEmpty():
                rect = _rect_in_window(window, control)
                assert inside.contains(rect), (control.objectName() or type(control).__name__, control.text()
                                                if hasattr(control, "text") else "", rect)
    readout = window.transport.readout  # the frame and time read-out whole ("… / 46.967 s" lost its unit)
    assert readout.width() >= readout.fontMetrics().horizontalAdvance(readout.text()), (readout.text(),
                                                                                        readout.width())
    plots = window.plots
    if plots.isVisible() and plots.stack.currentWidget() is plots.graphics:
        for key, plot in plots.plots.items():
            assert plot.getViewBox().height() >= MIN_PLOT_HEIGHT_PX, (key, plot.getViewBox().height())
            axis = plot.getAxis("left")  # its rotated label within the plot's height, not up into the legend
            label, box = axis.label.mapRectToScene(axis.label.boundingRect()), plot.sceneBoundingRect()
            assert label.top() >= box.top() - 1 and label.bottom() <= box.bottom() + 1, (key, label, box)
        width = plots.graphics.viewport().width()
        for key, legend in plots.legends.items():  # every legend entry whole, none cut at the panel's edge
            for _sample, label in legend.items:
                text = label.item.mapRectToScene(label.item.boundingRect())
                assert text.left() >= 0 and text.right() <= width, (key, label.text, text, width)


def test_every_workspace_fits_1280x720_and_documents_open_inside(qtbot, demo_window):
    window = demo_window
    window.resize(1280, 720)
    qtbot.waitUntil(lambda: window.size().width() == 1280 and window.size().height() == 720)
    hint = window.minimumSizeHint().expandedTo(window.minimumSize())
    assert hint.width() <= 1024 and hint.height() <= 640, hint
    for name in WORKSPACES:
        window.workspaces.switch(name)
        qtbot.wait(50)
        assert window.size().width() == 1280 and window.size().height() == 720, name
        _check_layout(window)
        hint = window.minimumSizeHint()
        assert hint.width() <= 1024 and hint.height() <= 640, (name, hint)
    for document in (window.panels["paired"], window.panels["evaluation"]):
        window.show_document(document)
        qtbot.wait(50)
        assert window.documents.currentWidget() is document and document.isVisible()
        assert window.size().width() == 1280 and window.size().height() == 720  # never grows the window
        _check_layout(window)


def test_each_workspace_remembers_its_arrangement(qtbot, make_window):
    first = make_window()
    first.workspaces.switch("retrieve")
    first.panels["docks"]["Retrieval"].hide()  # the user closes a dock in this workspace
    first.workspaces.switch("inspect")
    assert first.findChild(QDockWidget, "inspector").isVisible()
    first.workspaces.switch("retrieve")
    assert not first.panels["docks"]["Retrieval"].isVisible()  # remembered
    first.close()
    second = make_window()
    assert second.workspaces.current == "retrieve"  # the last workspace, and its arrangement
    assert not second.panels["docks"]["Retrieval"].isVisible()
    second.workspaces.switch("capture")
    assert second.panels["docks"]["Capture"].isVisible() and not second.findChild(QDockWidget, "inspector").isVisible()


def test_paired_playback_and_the_evaluation_take_the_plots_room(qtbot, window):
    """At 1280x720 the documents got a third of the width beside the retrieval panel and the plots; in front,
    they take the plots' room, and the plots come back with the 3D view (also after a workspace switch)."""
    window.resize(1280, 720)
    qtbot.waitUntil(lambda: window.size().width() == 1280)
    window.workspaces.switch("retrieve")
    plots_dock = window.workspaces.docks["plots"][0]
    qtbot.waitUntil(plots_dock.isVisible)
    for document in (window.panels["paired"], window.panels["evaluation"]):
        window.show_document(document)
        qtbot.waitUntil(lambda: not plots_dock.isVisible())
        qtbot.waitUntil(lambda d=document: d.width() > window.width() // 2)
        _check_layout(window)
    window.workspaces.switch("inspect")  # with the evaluation in front
    window.workspaces.switch("retrieve")
    assert not plots_dock.isVisible()
    window.show_document(window.view3d)
    qtbot.waitUntil(plots_dock.isVisible)
    window.workspaces.switch("inspect")
    window.workspaces.switch("retrieve")
    qtbot.waitUntil(plots_dock.isVisible)  # no arrangement was saved with the plots hidden by the rule
