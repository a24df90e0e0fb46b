# verify.pytest_plugin fixture: a stable system x' = -x + 4y, y' = -y (both
# eigenvalues -1) with a wrong candidate V = x^2 + y^2:
# V-dot = -2x^2 + 8xy - 2y^2 > 0 near x = y.  lyapunov[q] is falsified (a
# counterexample), mlf[q] fails (V rises along runs from the scenario).
name: plugin-fail
state: [x, y]
modes:
  q:
    flow:
      x: -x + 4*y
      y: -y
    lyapunov: x**2 + y**2
transitions: []
initial:
  mode: q
  state: {x: 0, y: 1}
scenario:
  state:
    x: uniform(0, 1)
    y: uniform(0.5, 1)
simulation: {horizon: 3}
checks:
  lyapunov:
    domain: {x: [-1, 1], y: [-1, 1]}
  mlf: {samples: 10, horizon: 3}
