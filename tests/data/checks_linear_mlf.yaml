# Two stable linear modes (Branicky's example): A1 = [[-0.1, -1], [2, -0.1]] for
# x1 >= 0 and A2 = [[-0.1, -2], [1, -0.1]] for x1 <= 0, switched on x1 = 0, with
# V1 = 2 x1^2 + x2^2 and V2 = x1^2/2 + x2^2: both decrease along their mode and are
# equal (x2^2) on the switching line, so the switch-in values decrease: MLF holds.
# Strict guards: with x1 <= 0 and x1 >= 0 the simulator lands exactly on x1 = 0 and
# loops at that instant (reported to the lead; see docs/checks.md).
name: checks-linear-mlf
state: [x1, x2]
modes:
  q1:
    flow: {x1: -0.1*x1 - x2, x2: 2*x1 - 0.1*x2}
    lyapunov: 2*x1**2 + x2**2
  q2:
    flow: {x1: -0.1*x1 - 2*x2, x2: x1 - 0.1*x2}
    lyapunov: x1**2/2 + x2**2
transitions:
  - {name: q1->q2, from: q1, to: q2, when: x1 < 0}
  - {name: q2->q1, from: q2, to: q1, when: x1 > 0}
initial:
  mode: q1
  state: {x1: 1, x2: 0}
scenario:
  state:
    x1: uniform(0.05, 1)
    x2: uniform(-1, 1)
simulation: {horizon: 20}
checks:
  mlf: {samples: 200, horizon: 20, seed: 0, confidence: 0.95}
  zeno: {samples: 3}
