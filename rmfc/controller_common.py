"""What every controller kind's config has (``ControllerCommon``), below the kinds.

A controller kind is a config class, in the module of its block, that subclasses
``ControllerCommon`` and declares its ``kind`` (the ``controller.kind`` name), whether it
has a ``force_loop``, ``model_knowledge(contact)`` (metrics.json's) and ``build(kit)``,
which makes its controller Diagram from a ``rmfc.diagrams.controller_kit.ControllerKit``
(read by name, not imported: the config sits below ``diagrams/``). It is registered by
its name in ``ControllerConfig`` (``rmfc/controller_config.py``).
"""

import dataclasses
from typing import ClassVar

from rmfc.schema import param, section

INCH = 0.0254
MAX_MASS = 1000.0  # kg
MAX_LENGTH = 10.0  # m, of an offset on the hand (payload, control point)
MAX_PERIOD = 1.0  # s, of the sensor and the servo


def offset_param(default, doc):
    return param(default, doc, "m", -MAX_LENGTH, MAX_LENGTH, size=3)


@dataclasses.dataclass
class LoadErrorConfig:
    """How wrongly the controller knows the payload (the hand it knows exactly).

    The simulated plant keeps the true payload; every controller uses the wrong one.
    """

    mass_factor: float = param(1.0, "controller's payload mass = factor x the true one", "", 0, 100, low_open=True)
    com_offset: list[float] = offset_param([0.0, 0.0, 0.0], "controller's payload centre of mass offset, in S")
    inertia_factor: float = param(1.0, "controller's principal moments = factor x true ones", "", 0, 100, low_open=True)


@dataclasses.dataclass
class ControllerCommon:
    """What every controller kind has: its servo period, gain, payload belief and C."""

    #: Whether it closes a force task's force on the sensor (``contact: !Surface``).
    force_loop: ClassVar[bool] = False

    servo_period: float = param(2e-3, "dt, the servo's period, a multiple of sensor.period (open)", "s", 0, MAX_PERIOD, low_open=True)
    # wn = 20 (our choice; the paper gives no wn) leaves the no-load case unstable: with
    # zeta = 42.5 the velocity loop's Kv dt = 2 zeta wn dt = 3.4 > 2. 10 gives Kv dt =
    # 1.7 for the lightest load (docs/algorithm.md, "Stability notes").
    wn: float = param(10.0, "servo natural frequency (open)", "rad/s", 0, 1e4, low_open=True)
    load_error: LoadErrorConfig = section(LoadErrorConfig, "the controller's belief about the payload")
    p_SC: list[float] = offset_param([INCH, INCH, 0.1616], "control point C in S = E, with E's orientation")

    @classmethod
    def like(cls, controller: "ControllerCommon") -> "ControllerCommon":
        """This kind, with the keys every kind has taken from ``controller``."""
        return cls(**{f.name: getattr(controller, f.name) for f in dataclasses.fields(ControllerCommon)})
