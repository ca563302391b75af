"""Wrist-sensor faults: white noise, constant bias, saturation and dropped samples."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np


@dataclasses.dataclass(frozen=True)
class SensorFaults:
    """What a sample goes through between the true wrench and the reading.

    All arrays are [moment; force] in S (N m, N), shape (6,). ``apply`` draws the
    noise and the dropout of sample k from ``(seed, k)`` alone (a counter-based
    generator), so a run is reproducible and no generator state is carried between
    ticks.
    """

    noise_sigma: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(6))
    bias: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(6))
    saturation: np.ndarray = dataclasses.field(default_factory=lambda: np.full(6, np.inf))
    dropout_probability: float = 0.0
    seed: int = 0

    @staticmethod
    def from_config(sensor) -> "SensorFaults":
        """From an rmfc.scenario.SensorConfig; empty lists mean the fault is off."""

        def six(values, default):
            return np.asarray(values, dtype=float) if values else np.full(6, default)

        return SensorFaults(
            noise_sigma=six(sensor.noise_sigma, 0.0),
            bias=six(sensor.bias, 0.0),
            saturation=six(sensor.saturation, np.inf),
            dropout_probability=sensor.dropout_probability,
            seed=sensor.seed,
        )

    @functools.cached_property
    def active(self) -> bool:
        """Whether any fault is on; with none, a reading is the clean wrench itself."""
        return bool(
            self.dropout_probability > 0 or np.any(self.noise_sigma) or np.any(self.bias)
            or np.any(np.isfinite(self.saturation))
        )

    def apply(self, clean: np.ndarray, held: np.ndarray, tick: int):
        """Returns (reading, dropped): a lost sample keeps the previous reading."""
        if not self.active:  # what the draws below would give, without making them
            return clean, False
        rng = np.random.default_rng([self.seed, tick])
        if rng.random() < self.dropout_probability:
            return held, True
        noisy = clean + self.bias + self.noise_sigma * rng.standard_normal(6)
        return np.clip(noisy, -self.saturation, self.saturation), False
