# A link's delays in one process, in whole sensor ticks (delays.*), on the paper's 8 kg
# scenario: the paper's compare-add against the delay-tolerant estimator
# (docs/algorithm.md, section 20). `rmfc sweep link_delays`. Each run's name is
# estimator|channel|ticks.
name: link_delays
base: paper_8kg
grid:
  controller.estimator: [!ForceConvergent {}, !DelayTolerant {}]
variants:
  - {}
  - {delays.actuation_ticks: 1}
  - {delays.actuation_ticks: 2}
  - {delays.actuation_ticks: 3}
  - {delays.actuation_ticks: 6}
  - {delays.state_ticks: 1}
  - {delays.state_ticks: 3}
  - {delays.wrench_ticks: 2}
  - {delays.wrench_ticks: 10}
run_name: "{s.controller.estimator.tag}|a{s.delays.actuation_ticks} s{s.delays.state_ticks} w{s.delays.wrench_ticks}"
