# A room heated with hysteresis: mode names `on` and `off` are booleans in YAML 1.1,
# strings for this loader.
name: thermostat
description: Room temperature T with a heater switched on below Tlow and off above Thigh.
state: [T]
parameters:
  a: 0.1              # heat loss rate [1/s]
  Tout: 10            # outside temperature
  H: 3                # heater power [K/s]
  Tlow: 19
  Thigh: 21
  Tmid: (Tlow + Thigh)/2
registers: {switches: 0}
let:
  dev: T - Tmid
modes:
  on:
    flow: {T: -a*(T - Tout) + H}
    invariant: T <= Thigh + 1e-6
    lyapunov: dev**2
  off:
    flow:
      T: -a*(T - Tout)
    invariant: T >= Tlow - 1e-6
transitions:
  - {from: on, to: off, when: T >= Thigh, reset: {switches: switches + 1}}
  - {from: off, to: on, when: T <= Tlow, reset: {switches: switches + 1}}
initial:
  mode: off
  state: {T: Thigh}
scenario:
  state: {T: "uniform(Tlow, Thigh)"}
  parameters:
    H: normal(3, 0.1)
    Tout: choice(0, 5, 10)
simulation: {horizon: 100, max_jumps: 500, event_tol: 1e-9}
checks:
  zeno: {samples: 4, horizon: 200}
  convergence: {mode: on, target: "T >= Thigh", samples: 10, horizon: 50}
