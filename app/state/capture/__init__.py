"""Capture without Qt: connecting to a device (real or simulated), recording a take, writing its files."""
