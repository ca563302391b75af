"""What watches a run: the divergence monitor and the Meshcat overlay."""
