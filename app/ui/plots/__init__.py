"""The linked plots of the open file (pitch, roll, acceleration; measured beside virtual)."""
