# y free: the equilibrium is the set {x = 0}; V = x**2 + (y - 0.5)**2 is 0.25 at (0, 0) on that set, yet 'proved'
# analyzer: lyapunov q: proved (negative definite, sign analysis); V-dot = -2*x**2 [0.12 s]
# REFUTED [V(x*) != 0] claim: proved; positive_definite: proved
#   refuting point: {'x': 0.0, 'y': 0.0}; V(x*) = 0.25
# audit: {"free": ["y"], "breakpoints": {}}
name: soundness
state: [x, y]
modes:
  q:
    flow: {x: "-x", y: "0"}
    lyapunov: "x**2 + (y - 0.5)**2"
initial: {mode: q, state: {x: 0, y: 0}}
checks:
  lyapunov:
    domain: {x: [-1, 1], y: [-1, 1]}
    free: [y]
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
