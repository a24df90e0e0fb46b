# x' = -x + 0.25, V = x**4 on [0.25, 0.75] (x* = 0 outside the box): V-dot = x**3*(1 - 4*x) is 0 at the box edge x = 0.25, yet the interval branch-and-bound reports property negative_definite (strict); found with a time variable: x' = -x + 0.25*sin(t), V-dot = 0 at (0.25, pi/2)
# analyzer: lyapunov q: unknown (negative definite, interval branch-and-bound); V-dot = -4*x**4 + x**3; the equilibrium x = 0 lies outside its domain [0.25, 0.75] [0.20 s]
# REFUTED [V-dot not negative definite] claim: unknown; property: negative_definite (interval branch-and-bound)
#   refuting point: {'x': 0.25}; V-dot = 0 >= 0
# audit: {"free": [], "breakpoints": {}, "registers": {}}
name: soundness
state: [x]
modes:
  q:
    flow: {x: "-x + 0.25"}
    lyapunov: "x**4"
initial: {mode: q, state: {x: 0.5}}
checks:
  lyapunov:
    domain: {x: [0.25, 0.75]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
    methods: [interval]
