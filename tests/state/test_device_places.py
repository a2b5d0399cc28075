"""Device places: one key and one format for capture and calibration; the old capture key is migrated once."""

import json

import pytest

from app.state.device_places import OLD_PREFIX, load_places, places_key, save_places


class Settings:
    """The part of QSettings the service uses, over a dict."""

    def __init__(self, values=None):
        self.values = dict(values or {})

    def value(self, key, default=None):
        return self.values.get(key, default)

    def setValue(self, key, value):  # noqa: N802 - QSettings' name
        self.values[key] = value

    def contains(self, key):
        return key in self.values

    def remove(self, key):
        self.values.pop(key, None)


@pytest.fixture(params=["dict", "qsettings"])
def settings(request, tmp_path):
    if request.param == "dict":
        return Settings()
    from PySide6.QtCore import QSettings
    return QSettings(str(tmp_path / "xmodal.ini"), QSettings.Format.IniFormat)


def test_the_key_is_the_set_of_ids_whatever_their_order_or_case():
    assert places_key(["00b40002", "00B40001"]) == places_key(["00B40001", "00B40002"]) \
        == "device_places/00B40001-00B40002"


def test_saved_places_read_back_for_the_same_set_only(settings):
    save_places(settings, ["00B40002", "00B40001"], {"00B40001": "hip", "00B40002": "head"})
    assert load_places(settings, ["00B40001", "00B40002"]) == {"00B40001": "hip", "00B40002": "head"}
    assert load_places(settings, ["00B40001"]) is None


def test_the_old_capture_key_is_read_once_and_moved_to_the_one_key(settings):
    ids = ["00B40001", "00B40002"]
    old = OLD_PREFIX + "00B40001-00B40002"
    settings.setValue(old, json.dumps({"00B40001": "hip", "00B40002": "head"}))
    assert load_places(settings, ids) == {"00B40001": "hip", "00B40002": "head"}
    assert not settings.contains(old)
    assert json.loads(settings.value(places_key(ids))) == {"00B40001": "hip", "00B40002": "head"}
    save_places(settings, ids, {"00B40001": "head", "00B40002": "hip"})  # a later choice is not undone
    assert load_places(settings, ids) == {"00B40001": "head", "00B40002": "hip"}


@pytest.mark.parametrize("raw", ["{not json", "[1, 2]", json.dumps({"00B40001": 3})])
def test_a_malformed_entry_is_as_if_nothing_were_remembered(settings, raw):
    settings.setValue(places_key(["00B40001"]), raw)
    assert load_places(settings, ["00B40001"]) is None
    settings.setValue(OLD_PREFIX + "00B40002", raw)
    assert load_places(settings, ["00B40002"]) is None and not settings.contains(OLD_PREFIX + "00B40002")
