# e1 = 0.5*(x - 1) with x' = 2*(x - 1) (unstable: e1' = 2*e1); the declared inverse x = -2*e1 + 1 is wrong (true: x = 2*e1 + 1); the analyzer notes the mismatch but still proves V-dot = -4*e1**2 < 0
# analyzer: lyapunov q: proved (negative definite, sign analysis); V-dot = -4.0*e1**2 [0.27 s]
# REFUTED [V-dot not negative definite] claim: proved; property: negative_definite (sign analysis)
#   refuting point: {'e1': -1.0}; V-dot = 4 >= 0
# audit: {"free": [], "breakpoints": {}, "true_inverse": {"x": "2*e1 + 1"}}
name: soundness
state: [x]
modes:
  q:
    flow: {x: "2*(x - 1)"}
    lyapunov: "(0.5*(x - 1))**2"
initial: {mode: q, state: {x: 0}}
checks:
  lyapunov:
    coordinates:
      q:
        error: {e1: "0.5*(x - 1)"}
        inverse: {x: "-2*e1 + 1"}
        lyapunov: "e1**2"
        domain: {e1: [-1, 1]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
