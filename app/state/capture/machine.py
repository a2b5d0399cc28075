"""The capture state machine: the states, the allowed transitions and what the user may do in each.

::

    idle ─Connect→ connecting ─opened→ connected ─Record→ starting ─attached→ recording
      ↑                │ failed          │  ↑  ↑            │ failed             │ Stop / lost
      └────────────────┘                 │  │  └────────────┘                    ↓
      ↑                                  │  └─────────────── written ────────── stopping
      └──── closed ── disconnecting ←─ Disconnect / lost (also after starting or stopping)

This is the one definition: :class:`~app.state.capture.model.CaptureState`
refuses any other transition, and the capture panel only renders
:func:`controls` of the current state and asks :func:`allows` before it acts
on a button or menu entry.  Qt-free.
"""

from __future__ import annotations

from dataclasses import dataclass

STATES = ("idle", "connecting", "connected", "starting", "recording", "stopping", "disconnecting")

#: state -> the states it may go to.
TRANSITIONS: dict[str, frozenset[str]] = {
    "idle": frozenset({"connecting"}),
    "connecting": frozenset({"connected", "idle"}),  # opened, or failed (nothing to close)
    "connected": frozenset({"starting", "disconnecting"}),
    "starting": frozenset({"recording", "connected", "disconnecting", "idle"}),  # a failed start: back, or lost
    "recording": frozenset({"stopping"}),  # also when the port vanishes: what was received is written first
    "stopping": frozenset({"connected", "disconnecting", "idle"}),  # the preview goes on, unless lost meanwhile
    "disconnecting": frozenset({"idle"}),
}

#: user intent -> the states in which it is honoured (elsewhere it is ignored).
INTENTS: dict[str, frozenset[str]] = {
    "connect": frozenset({"idle"}),
    "disconnect": frozenset({"connected"}),
    "record": frozenset({"connected"}),
    "stop": frozenset({"recording"}),
    "edit_places": frozenset({"connected"}),  # the places are fixed while a take is recorded
    "edit_settings": frozenset({"idle"}),  # port, rate, outputs: what is shown is what is recorded
}


def allows(state: str, intent: str) -> bool:
    """Whether ``intent`` (a key of :data:`INTENTS`) may act in ``state``."""
    return state in INTENTS[intent]


def check_transition(old: str, new: str) -> None:
    """Raise :class:`ValueError` naming both states unless ``old`` may go to ``new``."""
    if new not in TRANSITIONS:
        raise ValueError(f"unknown capture state {new!r}")
    if new != old and new not in TRANSITIONS[old]:
        raise ValueError(f"the capture cannot go from {old!r} to {new!r}")


@dataclass(frozen=True)
class Controls:
    """What the capture controls show in one state (the panel renders exactly this)."""

    settings_editable: bool  # port, kind, rate, outputs
    settings_visible: bool  # connected, the device text names the settings: the live views get the height
    connect_text: str  # "Connect" or "Disconnect"
    connect_enabled: bool
    record_enabled: bool
    stop_enabled: bool
    places_enabled: bool


def controls(state: str) -> Controls:
    """The :class:`Controls` of ``state``."""
    if state not in TRANSITIONS:
        raise ValueError(f"unknown capture state {state!r}")
    return Controls(
        settings_editable=allows(state, "edit_settings"),
        settings_visible=state in ("idle", "connecting"),
        connect_text="Connect" if state in ("idle", "connecting") else "Disconnect",
        connect_enabled=allows(state, "connect") or allows(state, "disconnect"),
        record_enabled=allows(state, "record"),
        stop_enabled=allows(state, "stop"),
        places_enabled=allows(state, "edit_places"),
    )
