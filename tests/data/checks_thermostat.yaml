# A thermostat with hysteresis: the heater goes on below Tlow and off above Thigh
# (two switching surfaces), so switches are separated by at least the time to heat
# or cool through Thigh - Tlow: no chatter, no Zeno.  The convergence check bounds
# the heating time from Tlow to Thigh by a rate inequality proven on the box.
name: checks-thermostat
state: [T]
parameters: {a: 0.1, Tout: 10, H: 3, Tlow: 19, Thigh: 21}
modes:
  heat:
    flow: {T: -a*(T - Tout) + H}
  cool:
    flow: {T: -a*(T - Tout)}
transitions:
  - {name: heat->cool, from: heat, to: cool, when: T >= Thigh}
  - {name: cool->heat, from: cool, to: heat, when: T <= Tlow}
initial:
  mode: cool
  state: {T: Thigh}
scenario:
  state: {T: "uniform(Tlow, Thigh)"}
  parameters:
    H: uniform(2.5, 3.5)
    Tout: choice(0, 5, 10)
simulation: {horizon: 100, max_jumps: 500}
checks:
  zeno: {samples: 4, horizon: 100}
  convergence: {mode: heat, target: "T >= Thigh", samples: 10, horizon: 50}
