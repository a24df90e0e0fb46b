# x' = -0.3*x + 0.1*x + 0.2*x is exactly 0 with decimals (0.1 is 1/10): V-dot = -2*y**2 <= 0; the analyzer adds the literals as binary floats (V-dot = 5.55e-17*x**2 - 2*y**2) and 'refutes' V with V-dot = 1.4e-17 > 1e-30
# analyzer: lyapunov q: falsified (V-dot > 0 somewhere); V-dot = 5.55111512312578e-17*x**2 - 2*y**2; counterexample x=0.5, y=0 (V-dot = 1.39e-17) [0.27 s]
# REFUTED [V-dot counterexample does not violate] claim: falsified (Vdot) at {'x': 0.5, 'y': 0.0}
#   refuting point: {'x': 0.5, 'y': 0.0}; V-dot = 1.5340917079055395e-92 there (not > 0)
# audit: {"free": [], "breakpoints": {}}
name: soundness
state: [x, y]
modes:
  q:
    flow: {x: "-0.3*x + 0.1*x + 0.2*x", y: "-y"}
    lyapunov: "x**2 + y**2"
initial: {mode: q, state: {x: 0, y: 0}}
checks:
  lyapunov:
    domain: {x: [-1, 1], y: [-1, 1]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
