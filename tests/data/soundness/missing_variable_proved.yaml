# V = x**2 misses y (y' = y diverges): 'proved negative definite'; V is not positive definite in (x, y) and V-dot = 0 on {x = 0}
# analyzer: lyapunov q: proved (negative definite, sign analysis); V-dot = -2*x**2 [0.80 s]
# REFUTED [V not positive definite] claim: proved; positive_definite: proved
#   refuting point: {'x': 0.0, 'y': -1.0}; V = 0 <= 0 away from x*
# REFUTED [V-dot not negative definite] claim: proved; property: negative_definite (sign analysis)
#   refuting point: {'x': 0.0, 'y': -1.0}; V-dot = 0 >= 0
# audit: {"free": [], "breakpoints": {}}
name: soundness
state: [x, y]
modes:
  q:
    flow: {x: "-x", y: "y"}
    lyapunov: "x**2"
initial: {mode: q, state: {x: 0, y: 0}}
checks:
  lyapunov:
    domain: {x: [-1, 1], y: [-1, 1]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
