"""The controllers RMFC is compared with: operational-space control, J^T PD with gravity, and IK with joint inverse dynamics."""
