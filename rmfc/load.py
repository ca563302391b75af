"""What the controller knows about everything beyond the wrist sensor (docs/algorithm.md, section 1)."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import RotationalInertia, SpatialInertia


@dataclasses.dataclass(frozen=True)
class LoadModel:
    """Mass properties of hand + object, as seen from the sensor frame S.

    Attributes:
        mass: m_e, total mass beyond the sensor (kg).
        X_SM: pose of the mass-centre frame M in S; M's origin is the centre of mass
            and its axes are principal axes of inertia ("MASS" in the paper).
        I_M: principal moments (Ixx, Iyy, Izz) about M's axes (kg m^2), shape (3,).
    """

    mass: float
    X_SM: RigidTransform
    I_M: np.ndarray

    def mass_matrix(self) -> np.ndarray:
        """The paper's M, in Drake's [rotational; translational] order."""
        return np.diag(np.concatenate([self.I_M, np.full(3, self.mass)]))

    def spatial_inertia_matrix(self) -> np.ndarray:
        """M_e about S's origin, in S: the 6 x 6 matrix that maps the spatial
        acceleration of S ([angular; linear]) to the wrench the load needs there."""
        R_SM = self.X_SM.rotation()
        I_central = RotationalInertia(*self.I_M).ReExpress(R_SM)
        M = SpatialInertia.MakeFromCentralInertia(self.mass, self.X_SM.translation(), I_central)
        return M.CopyToFullMatrix6()

    def at(self, X_SF: RigidTransform) -> "LoadAtPoint":
        """The load seen from the frame F fixed to the hand (``X_SF`` in S): where a
        servo that acts at F (a force task's, at the control point) takes its M."""
        S = SpatialInertia.MakeFromCentralInertia(
            self.mass, self.X_SM.translation(), RotationalInertia(*self.I_M).ReExpress(self.X_SM.rotation()))
        M = S.Shift(X_SF.translation()).ReExpress(X_SF.rotation().inverse()).CopyToFullMatrix6()
        M[:3, 3:] = M[3:, :3] = 0.0  # the servo's M at F: rotational inertia about F, and the mass
        return LoadAtPoint(self.mass, X_SF, M)

    @staticmethod
    def from_spatial_inertia(M_SSo_S: SpatialInertia) -> LoadModel:
        """Principal-axis load model from a spatial inertia about S's origin, in S."""
        mass = M_SSo_S.get_mass()
        p_SM_S = M_SSo_S.get_com()
        I_SM_S = M_SSo_S.Shift(p_SM_S).CalcRotationalInertia()
        moments, R_SM = I_SM_S.CalcPrincipalMomentsAndAxesOfInertia()
        return LoadModel(mass, RigidTransform(R_SM, p_SM_S), np.asarray(moments))



@dataclasses.dataclass(frozen=True)
class LoadAtPoint:
    """The load as a servo at a point F of the hand sees it (``LoadModel.at``): its
    mass, F's pose ``X_SM`` in S (the servo's M), and ``mass_matrix``, 6 x 6 in F's
    [rotational; translational] order: the rotational inertia about F and the mass,
    without the spatial inertia's coupling between them. The servo then commands at F
    the moment its rotation needs and the force its translation needs: a translation
    command at a probe that friction holds pushes the probe, instead of pivoting the
    hand about it (docs/contact.md)."""

    mass: float
    X_SM: RigidTransform
    M_F: np.ndarray

    def mass_matrix(self) -> np.ndarray:
        return self.M_F
