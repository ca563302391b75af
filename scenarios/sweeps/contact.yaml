# The force task's targets and its baselines (docs/contact.md): the shipped `contact`
# scenario, with a 3 kg load as well, with a 2 N sensor bias and the load's mass
# configured 50 % off (the tare weighing the load at rest), and with the face tilted 5
# degrees without the controller being told; then the baselines on the same task: the
# hybrid OSC (the same force loop on Khatib's controller), an impedance push (a Jᵀ PD
# with the model's gravity, FZI style, its target 5 mm into the face, the force left
# uncontrolled) and RMFC's servo making the same push with no force loop (an ablation).
# `rmfc sweep contact`; contact.md is the table, contact_comparison.png the plot.
name: contact
base: contact
variants:
  - {name: "probe"}
  - {name: "probe + 3 kg", payload.mass: 3.0}
  - {name: "3 kg, bias 2 N, mass +50 %", payload.mass: 3.0, sensor.bias: [0, 0, 0, 0, 0, 2.0],
     controller.load_error.mass_factor: 1.5, controller.tare: !Weigh {}}
  - {name: "3 kg, bias 2 N, mass -50 %", payload.mass: 3.0, sensor.bias: [0, 0, 0, 0, 0, 2.0],
     controller.load_error.mass_factor: 0.5, controller.tare: !Weigh {}}
  - {name: "face tilted 5 deg", contact.tilt: 0.0873}
  # The hybrid OSC has none of the stiff face's blocks: it runs on the old soft face,
  # 2e4 N/m (on the shipped 3e5 it loses contact 739 ms after the ramp; docs/contact.md).
  - {name: "hybrid OSC (baseline)", controller: !Osc {p_SC: [0, 0, 0.2], wn: 50.0}, contact.stiffness: 2.0e+4}
  - {name: "hybrid OSC + 3 kg (baseline)", payload.mass: 3.0, controller: !Osc {p_SC: [0, 0, 0.2], wn: 50.0},
     contact.stiffness: 2.0e+4}
  - {name: "impedance push 5 mm, JT PD (baseline)", controller: !JtGravity {p_SC: [0, 0, 0.2], wn: 50.0},
     contact.push_depth: 0.005}
  - {name: "RMFC servo, push 5 mm, no force loop (ablation)", contact.push_depth: 0.005}
