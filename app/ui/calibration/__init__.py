"""Real paired recordings in the window: sensor placements per file, device places, calibration view."""
