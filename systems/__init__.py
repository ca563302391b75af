"""One LeafSystem per stage of the RMFC scheme."""
