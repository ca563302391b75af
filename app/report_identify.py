"""The identification report of ``rmfc identify``: the payload's estimates against the truth."""

from __future__ import annotations

import numpy as np


def identification_report(static, moving, truth, bias) -> tuple:
    """(record for identification.json, markdown) of payload estimates against the truth.

    ``truth`` is the simulated load (rmfc.load.LoadModel) beyond the sensor, ``bias``
    the sensor's true bias (6).
    """
    rows = [("mass (kg)", static.mass, static.mass_se, truth.mass)]
    rows += [(f"com {a} (m)", static.com[i], static.com_se[i], truth.X_SM.translation()[i]) for i, a in enumerate("xyz")]
    rows += [(f"bias {n}", static.bias[i], static.bias_se[i], bias[i]) for i, n in enumerate(("nx", "ny", "nz", "fx", "fy", "fz"))]
    record = {
        "static": {name: {"estimate": est, "standard_error": se, "truth": true} for name, est, se, true in rows},
        "static_condition_number": static.condition_number,
    }
    lines = ["| parameter | estimate | standard error | truth |", "|---|---|---|---|"]
    lines += [f"| {n} | {e:.6g} | {se:.2g} | {t:.6g} |" for n, e, se, t in rows]
    lines.append(f"\nStatic regressor condition number: {static.condition_number:.3g}\n")
    if moving is not None:
        true_I = truth.X_SM.rotation().matrix() @ np.diag(truth.I_M) @ truth.X_SM.rotation().matrix().T
        record["dynamic"] = {
            "mass": moving.mass, "com": list(moving.com), "inertia_about_com": moving.inertia_com.tolist(),
            "inertia_about_com_truth": true_I.tolist(), "condition_number": moving.condition_number,
        }
        lines.append(
            f"With motion: mass {moving.mass:.6g} kg, inertia about the centre of mass (kg m^2, in S)\n"
            f"estimated {np.round(moving.inertia_com, 6).tolist()}\ntrue      {np.round(true_I, 6).tolist()}\n"
            f"condition number {moving.condition_number:.3g}\n"
        )
    return record, "\n".join(lines) + "\n"
