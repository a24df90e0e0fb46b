# A unicycle circling a point: the state variable `y` and the register `n` must stay
# names (YAML 1.1 reads y/n/yes/no/on/off as booleans).
name: unicycle
state: [x, y, theta]
parameters: {v: 1.0, w: 0.5, r0: v/w}
registers: {n: 0, no: 1}
let:
  rho: hypot(x, y)
  V: (rho - r0)**2/2
modes:
  drive:
    flow: {x: v*cos(theta), y: v*sin(theta), theta: w}
    lyapunov: V
  turn:
    flow: {x: 0, y: 0, theta: -w}
transitions:
  - name: stop
    from: drive
    to: turn
    when: y >= 0.5
    provided: x > 0
    reset: {n: n + 1, y: 0.5}
  - from: turn
    to: drive
    when: theta <= 0
  - from: turn
    to: drive
    when: t >= 100
initial:
  mode: drive
  state: {x: r0, y: 0, theta: pi/2}
  registers: {no: rho + 1}
plot:
  xy: [x, y]
  circles:
    - {x: 0, y: 0, r: r0, label: reference circle}
simulation:
  horizon: 20
  rtol: 1e-9
  atol: 1e-12
  max_step: .inf
  max_jumps: 1000
  max_jumps_per_instant: 10
checks:
  lyapunov:
    modes: [drive]
    domain: {x: [-1, 1], y: [-1, 1], theta: [-3, 3]}
    equilibrium: {x: 2, y: 0}
  mlf: {samples: 100, horizon: 10, seed: 0, confidence: 0.95, modes: [drive], relax: 0.0}
