"""Build the RMFC diagram from a scenario, simulate it, plot the control-point error.

    python examples/quickstart.py [SECONDS] [--out FOLDER]   # the whole scenario, into out/quickstart/
"""

import argparse
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from rmfc.diagrams import MakeRmfcDiagram  # noqa: E402
from rmfc.scenario import load_scenario  # noqa: E402
from rmfc.app.simulate import control_point_errors  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("seconds", type=float, nargs="?", default=4.9, help="simulated time (default: the whole scenario)")
parser.add_argument("--out", type=Path, default=Path("out/quickstart"), help="the plot's folder (default out/quickstart)")
args = parser.parse_args()

scenario = load_scenario("paper").with_(**{"payload.mass": 8.0})
diagram = MakeRmfcDiagram(scenario)  # pass meshcat=Meshcat() to watch it
simulator = Simulator(diagram)
duration = args.seconds
simulator.AdvanceTo(duration)

context = simulator.get_context()
t = diagram.GetSubsystemByName("state_log").FindLog(context).sample_times()
p_error, _ = control_point_errors(scenario, diagram, context)
plt.plot(t, p_error.T * 1e3, label=["X", "Y", "Z"])
plt.xlabel("time (s)")
plt.ylabel("control-point error (mm)")
plt.legend()
args.out.mkdir(parents=True, exist_ok=True)  # under out/, as the rmfc command writes: not the current folder
plt.savefig(args.out / "quickstart.png", dpi=100)
print(f"final error {1e3 * np.linalg.norm(p_error[:, -1]):.4f} mm after {duration} s")  # the norm, as metrics.json
print(f"wrote {args.out / 'quickstart.png'}")
