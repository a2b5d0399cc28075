"""The window's live reconstruction: a connected device's body drawn from a motion library (issue 21)."""
