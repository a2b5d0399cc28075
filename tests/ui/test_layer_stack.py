"""The 3D view's layer stack works only with the collaborators it is given (no view attributes)."""

from __future__ import annotations

import pytest

from app.ui.view3d.layer_host import LayerStack
from app.ui.view3d.layers import LayerView, SceneLayer


class _Renderer:
    def __init__(self):
        self.props = set()

    def AddViewProp(self, actor):  # noqa: N802 - VTK's name
        self.props.add(actor)

    def RemoveViewProp(self, actor):  # noqa: N802 - VTK's name
        self.props.discard(actor)


class _Plotter:
    def __init__(self):
        self.renderer, self.views = _Renderer(), []

    def view_vector(self, direction, viewup):
        self.views.append((direction, viewup))

    def reset_camera(self, bounds=None):
        pass


class _Scene:
    shown = True

    def set_shown(self, shown):
        self.shown = shown


class _Cover(SceneLayer):
    covers_body = True
    view = LayerView((1, 0, 0), (0, 0, 1), (0, 1, 0, 1, 0, 1))

    def __init__(self, priority=0):
        super().__init__()
        self.priority = priority


@pytest.fixture
def stack():
    plotter, scene, static = _Plotter(), _Scene(), ["floor", "axes"]
    plotter.renderer.props.update(static)
    calls = []
    layers = LayerStack(plotter, scene, static, lambda: calls.append("uncovered"),
                        lambda moved: calls.append(("changed", moved)))
    return layers, plotter, scene, calls


def test_a_covering_layer_hides_the_body_and_the_floor_and_gives_them_back(stack):
    layers, plotter, scene, calls = stack
    plain = layers.add("plain", SceneLayer())
    assert plain.attached and scene.shown and calls[-1] == ("changed", False)
    cover = layers.add("cover", _Cover())
    assert cover.attached and not scene.shown and not plotter.renderer.props
    assert plotter.views == [((1, 0, 0), (0, 0, 1))] and calls[-1] == ("changed", True)
    layers.remove("cover")
    assert "cover" not in layers and not cover.attached and scene.shown
    assert plotter.renderer.props == {"floor", "axes"} and "uncovered" in calls


def test_only_the_covering_layer_of_highest_priority_is_attached(stack):
    layers, _plotter, _scene, _calls = stack
    low, high = layers.add("low", _Cover(0)), layers.add("high", _Cover(5))
    assert high.attached and not low.attached and layers.covering() is high
    layers.remove("high")
    assert low.attached and layers["low"] is low and layers.names() == ["low"]
