# verify.pytest_plugin fixture: a stable linear system x' = -x + y, y' = -x - y with
# the correct quadratic Lyapunov function V = x^2 + y^2 (V-dot = -2x^2 - 2y^2).
# Every check passes: lyapunov[q] (proved), mlf[q] (20 runs), zeno.
name: plugin-pass
state: [x, y]
modes:
  q:
    flow:
      x: -x + y
      y: -x - y
    lyapunov: x**2 + y**2
transitions: []
initial:
  mode: q
  state: {x: 1, y: 0}
scenario:
  state:
    x: uniform(-1, 1)
    y: uniform(-1, 1)
simulation: {horizon: 5}
checks:
  lyapunov:
    domain: {x: [-1, 1], y: [-1, 1]}
  mlf: {samples: 20, horizon: 5}
  zeno: {samples: 2, horizon: 5}
