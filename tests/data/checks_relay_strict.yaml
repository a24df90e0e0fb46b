# The sliding relay with strict guards: the state just after each crossing is
# strictly past x = 0, so the simulator does not loop at one instant; it chatters
# with dwell times of the order of the event tolerance until max_jumps.
name: checks-relay-strict
state: [x]
parameters: {x0: 1.0}
modes:
  pos:
    flow: {x: -1}
  neg:
    flow: {x: 1}
transitions:
  - {name: pos->neg, from: pos, to: neg, when: x < 0}
  - {name: neg->pos, from: neg, to: pos, when: x > 0}
initial:
  mode: pos
  state: {x: x0}
simulation: {horizon: 3, max_jumps: 300}
checks:
  zeno: {horizon: 3}
