# Fault levels on the paper's scenario with the 3 kg cube, RMFC (N = 2) and OSC side by side:
# `rmfc robustness` (or `rmfc sweep robustness`). Each run's name is fault|level|unit, which
# the robustness table reads. Forces in N; moments are a tenth of that, in N m.
name: robustness
grid:
  controller.kind: [rmfc, osc]
  payload.mass: [3.0]
variants:
  - {name: "none||"}
  # sensor noise sigma (N (N m: /10))
  - {name: "sensor noise sigma|0.1|N (N m: /10)", sensor.noise_sigma: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]}
  - {name: "sensor noise sigma|0.5|N (N m: /10)", sensor.noise_sigma: [0.05, 0.05, 0.05, 0.5, 0.5, 0.5]}
  - {name: "sensor noise sigma|2|N (N m: /10)", sensor.noise_sigma: [0.2, 0.2, 0.2, 2.0, 2.0, 2.0]}
  - {name: "sensor noise sigma|10|N (N m: /10)", sensor.noise_sigma: [1.0, 1.0, 1.0, 10.0, 10.0, 10.0]}
  # sensor bias (N (N m: /10))
  - {name: "sensor bias|0.5|N (N m: /10)", sensor.bias: [0.05, 0.05, 0.05, 0.5, 0.5, 0.5]}
  - {name: "sensor bias|2|N (N m: /10)", sensor.bias: [0.2, 0.2, 0.2, 2.0, 2.0, 2.0]}
  - {name: "sensor bias|5|N (N m: /10)", sensor.bias: [0.5, 0.5, 0.5, 5.0, 5.0, 5.0]}
  - {name: "sensor bias|20|N (N m: /10)", sensor.bias: [2.0, 2.0, 2.0, 20.0, 20.0, 20.0]}
  # sensor dropout (probability)
  - {name: "sensor dropout|0.1|probability", sensor.dropout_probability: 0.1}
  - {name: "sensor dropout|0.3|probability", sensor.dropout_probability: 0.3}
  - {name: "sensor dropout|0.6|probability", sensor.dropout_probability: 0.6}
  - {name: "sensor dropout|0.9|probability", sensor.dropout_probability: 0.9}
  # sensor saturation (N (N m: /10))
  - {name: "sensor saturation|100|N (N m: /10)", sensor.saturation: [10.0, 10.0, 10.0, 100.0, 100.0, 100.0]}
  - {name: "sensor saturation|40|N (N m: /10)", sensor.saturation: [4.0, 4.0, 4.0, 40.0, 40.0, 40.0]}
  - {name: "sensor saturation|20|N (N m: /10)", sensor.saturation: [2.0, 2.0, 2.0, 20.0, 20.0, 20.0]}
  - {name: "sensor saturation|10|N (N m: /10)", sensor.saturation: [1.0, 1.0, 1.0, 10.0, 10.0, 10.0]}
  # payload mass known as (x true)
  - {name: "payload mass known as|0.5|x true", controller.load_error.mass_factor: 0.5}
  - {name: "payload mass known as|0.8|x true", controller.load_error.mass_factor: 0.8}
  - {name: "payload mass known as|1.25|x true", controller.load_error.mass_factor: 1.25}
  - {name: "payload mass known as|1.5|x true", controller.load_error.mass_factor: 1.5}
  # payload COM known off by (m along S x)
  - {name: "payload COM known off by|0.01|m along S x", controller.load_error.com_offset: [0.01, 0.0, 0.0]}
  - {name: "payload COM known off by|0.03|m along S x", controller.load_error.com_offset: [0.03, 0.0, 0.0]}
  - {name: "payload COM known off by|0.1|m along S x", controller.load_error.com_offset: [0.1, 0.0, 0.0]}
  # joint torque limit (N m or N)
  - {name: "joint torque limit|200|N m or N", plant.torque_limits: [200.0, 200.0, 200.0, 200.0, 200.0, 200.0]}
  - {name: "joint torque limit|100|N m or N", plant.torque_limits: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]}
  - {name: "joint torque limit|50|N m or N", plant.torque_limits: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]}
  - {name: "joint torque limit|25|N m or N", plant.torque_limits: [25.0, 25.0, 25.0, 25.0, 25.0, 25.0]}
