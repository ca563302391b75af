# RMFC made robust to a biased, noisy sensor and a wrong payload (docs/robust.md;
# docs/algorithm.md, sections 14-18). Still no inertial model of the arm: the load model,
# the kinematics, the wrist sensor, and the sum of the link masses the paper's zeta uses.
# `rmfc paper --scenario scenarios/robust.yaml` runs the paper's grid with it;
# `rmfc sweep scenarios/sweeps/robust.yaml` compares it with the paper's RMFC and OSC.
name: robust
controller:
  wn: 20.0                  # rad/s: our choice (the paper gives no wn), stable once zeta is capped
  servo: !Pid               # integral of the mass-centre error, clamped (anti-windup)
    damping: !CappedZeta    # zeta = min((m_a + m_e)/m_e, zeta_max)
      zeta_max: 20.0        # Kv dt = 2 zeta_max wn dt = 1.6 < 2 with no load
    integral_time: 0.2      # s: Ki = Kp / 0.2, times the payload's share of m_e
    integral_scaling: payload_share
    integral_limit: [1000.0, 20.0]  # rad/s^2, m/s^2: the most the integral may command
  estimator: !LoadMatched   # g = min(6, max(1, 0.14 (m_a + m_e)/m_e)): a faster force loop for light loads
    ratio: 0.14
    skip_stale: true        # a held (lost) sensor sample is not compared twice
  tare: !Weigh              # offset and load mass from the first 100 ms (impulse-corrected)
    samples: 100
