# verify.pytest_plugin fixture: the flow of mode q misses the state variable y, so
# the file does not load (ModelError at the flow's line): a collection error.
name: plugin-broken
state: [x, y]
modes:
  q:
    flow:
      x: -x
    lyapunov: x**2 + y**2
transitions: []
initial:
  mode: q
  state: {x: 1, y: 0}
checks:
  lyapunov: {}
