"""The application: simulate, report, sweep, Meshcat viewer and the rmfc command."""
