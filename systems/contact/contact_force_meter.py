"""The true contact force on the probe, from the simulated plant's contact results."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem


class ContactForceMeter(LeafSystem):
    """What the face pushes the hand with, as the simulation has it (for the metrics).

    .. pydrake_system::

        name: ContactForceMeter
        input_ports:
        - contact_results
        output_ports:
        - f_W_contact

    ``f_W_contact`` is the sum of the contact forces between the world (the surface) and
    ``body`` (the hand, which carries the probe), on the hand, in W (N): the point
    contacts' and the hydroelastic contacts' (each the integrated pressure over its
    contact surface), sampled every ``period`` from t = 0 and held. No controller reads
    it: a real arm has only its wrist sensor.

    Args:
        plant: the simulated MultibodyPlant (finalized).
        body: the body the probe is on.
        period: sample period (s).
    """

    def __init__(self, plant, body, period: float):
        super().__init__()
        world = plant.world_body()
        self._world, self._body = world.index(), body.index()
        # A hydroelastic contact names geometries, not bodies: each side's, once.
        self._world_geometries = frozenset(plant.GetCollisionGeometriesForBody(world))
        self._body_geometries = frozenset(plant.GetCollisionGeometriesForBody(body))
        self._results = self.DeclareAbstractInputPort(
            "contact_results", plant.get_contact_results_output_port().Allocate())
        self._force = self.DeclareDiscreteState(BasicVector(np.zeros(3)))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)
        self.DeclareStateOutputPort("f_W_contact", self._force)

    def _sample(self, context, discrete_state):
        results = self._results.Eval(context)
        total = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            bodies = (info.bodyA_index(), info.bodyB_index())
            if bodies == (self._world, self._body):
                total += info.contact_force()  # on B, the hand
            elif bodies == (self._body, self._world):
                total -= info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            M, N = surface.id_M(), surface.id_N()  # F_Ac_W is on A, M's body
            if M in self._body_geometries and N in self._world_geometries:
                total += info.F_Ac_W().translational()
            elif M in self._world_geometries and N in self._body_geometries:
                total -= info.F_Ac_W().translational()
        discrete_state.set_value(self._force, total)
