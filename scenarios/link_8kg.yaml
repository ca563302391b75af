# The paper's 8 kg scenario with the force loop for a real link: the delay-tolerant
# estimator compares each sensor sample against the wrench still in flight (the
# robot reports what it applied), so a network's delays and losses do not make the
# compare-add diverge (docs/algorithm.md, section 20; docs/lcm.md). Every key not
# given keeps the paper's value.
name: link_8kg
payload:
  mass: 8.0
controller: !Rmfc
  estimator: !DelayTolerant {}
