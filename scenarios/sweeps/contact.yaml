# The force task's targets (docs/contact.md): the shipped `contact` scenario, with a 3 kg
# load as well, with a 2 N sensor bias and the load's mass configured 50 % off (the
# tare weighing the load at rest), and with the face tilted 5 degrees without the
# controller being told; and the baseline of an impedance push, the probe's target 5 mm
# into the face with no force control. `rmfc sweep contact`; contact.md is the table.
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
  - {name: "impedance push 5 mm (baseline)", contact.push_depth: 0.005}
