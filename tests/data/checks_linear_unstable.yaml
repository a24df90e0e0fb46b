# The same two stable linear modes as checks_linear_mlf.yaml, switched on the sign of
# x1*x2: A1 in the quadrants where x1 x2 > 0, A2 where x1 x2 < 0.  Each mode is
# stable, the switched system diverges (Branicky, Liberzon): V1 at the switches into
# q1 grows, the MLF condition fails.
name: checks-linear-unstable
state: [x1, x2]
modes:
  q1:
    flow: {x1: -0.1*x1 - x2, x2: 2*x1 - 0.1*x2}
    lyapunov: 2*x1**2 + x2**2
  q2:
    flow: {x1: -0.1*x1 - 2*x2, x2: x1 - 0.1*x2}
    lyapunov: x1**2/2 + x2**2
transitions:
  - {name: q1->q2, from: q1, to: q2, when: x1*x2 < 0}
  - {name: q2->q1, from: q2, to: q1, when: x1*x2 > 0}
initial:
  mode: q1
  state: {x1: 1, x2: 0.5}
scenario:
  state:
    x1: uniform(0.1, 1)
    x2: uniform(0.1, 1)
simulation: {horizon: 20}
checks:
  mlf: {samples: 50, horizon: 20, seed: 0}
