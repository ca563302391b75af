"""Robust variants of the stages, beyond the paper: the sensor tare, the integral servo, the load-matched and the delay-tolerant force loops."""
