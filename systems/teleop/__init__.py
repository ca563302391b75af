"""Teleoperation: the target a user moves in Meshcat, kept within reach of the arm."""
