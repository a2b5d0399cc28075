"""Playback: the clock that advances the session frame, and the transport bar that drives it."""
