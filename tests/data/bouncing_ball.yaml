name: bouncing-ball                 # required
description: A ball dropped from rest; restitution e.
state: [h, v]                       # ordered continuous state variables
parameters: {g: 9.81, e: 0.8, h0: 10.0}   # numbers; `--set e=0.5` overrides
registers: {n: 0}                   # optional discrete memory: constant along flows, set by resets
let:                                # optional named expressions, in order, acyclic
  E: v**2/2 + g*h
modes:
  fall:
    flow: {h: v, v: -g}             # every state variable, no other
    invariant: h >= -1e-9           # optional
    lyapunov: E                     # optional candidate for this mode
transitions:
  - name: bounce                    # optional; default "<from>-><to>#k"
    from: fall
    to: fall
    when: h <= 0                    # fires when h - 0 crosses zero downward (or holds on entry)
    provided: v < 0                 # optional condition checked at that instant
    reset: {v: -e*v, n: n + 1}      # simultaneous; unlisted variables keep their values
initial:
  mode: fall
  state: {h: h0, v: 0}              # expressions of parameters
  registers: {n: 0}                 # expressions of parameters, the initial state and lets
scenario:                           # optional: distributions for Monte-Carlo checks
  state:
    h: uniform(5, 15)
  parameters:
    e: uniform(0.5, 0.9)
checks:                             # optional: what `verify check` runs
  zeno: {horizon: 20}
