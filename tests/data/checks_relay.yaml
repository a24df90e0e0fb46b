# The sliding relay x' = -sign(x) as an automaton: from any x0 it reaches 0 at
# t = |x0| and then chatters (Filippov sliding on x = 0).
name: checks-relay
state: [x]
parameters: {x0: 1.0}
modes:
  pos:
    flow: {x: -1}
  neg:
    flow: {x: 1}
transitions:
  - {name: pos->neg, from: pos, to: neg, when: x <= 0}
  - {name: neg->pos, from: neg, to: pos, when: x >= 0}
initial:
  mode: pos
  state: {x: x0}
simulation: {horizon: 3, max_jumps: 1000}
checks:
  zeno: {horizon: 3}
