# Two modes whose guards both hold where the run starts: every jump lands where the
# other mode's guard already holds, so the run loops at t = 0 (an instant loop).
name: checks-instant-loop
state: [x]
modes:
  a:
    flow: {x: -1}
  b:
    flow: {x: -1}
transitions:
  - {name: a->b, from: a, to: b, when: x <= 0}
  - {name: b->a, from: b, to: a, when: x <= 0}
initial:
  mode: a
  state: {x: -1}
simulation: {horizon: 1, max_jumps_per_instant: 50}
checks:
  zeno: {horizon: 1}
