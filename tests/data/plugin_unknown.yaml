# verify.pytest_plugin fixture: a clock that jumps every 0.1 s, stopped by
# simulation.max_jumps = 5 long before the horizon.  The jump times do not contract
# (no Zeno), there is no chatter: the Zeno check is undecided (verdict unknown), which
# the plugin reports as a skipped item.
name: plugin-unknown
state: [x]
modes:
  tick:
    flow: {x: 1}
transitions:
  - {name: reset, from: tick, to: tick, when: x >= 0.1, reset: {x: 0}}
initial:
  mode: tick
  state: {x: 0}
simulation: {horizon: 10, max_jumps: 5}
checks:
  zeno: {structural: false}
