# e1 = 0.5*(x - 1), x' = -2*(x - 1) (stable: e1' = -2*e1); the declared inverse x = e1/0.5 + 1.5 is off by 0.5; the analyzer's 'counterexample' is not one (true V-dot < 0 there)
# analyzer: lyapunov q: falsified (V-dot > 0 somewhere); V-dot = 2*e1*(-2.0*e1 - 0.5); counterexample e1=-0.119246 (V-dot = 0.0624) [0.45 s]
# REFUTED [V-dot counterexample does not violate] claim: falsified (Vdot) at {'e1': -0.11924569056843204}
#   refuting point: {'e1': -0.11924569056843204}; V-dot = -0.056878138876568965 there (not > 0)
# audit: {"free": [], "breakpoints": {}, "true_inverse": {"x": "2*e1 + 1"}}
name: soundness
state: [x]
modes:
  q:
    flow: {x: "-2*(x - 1)"}
    lyapunov: "(0.5*(x - 1))**2"
initial: {mode: q, state: {x: 0}}
checks:
  lyapunov:
    coordinates:
      q:
        error: {e1: "0.5*(x - 1)"}
        inverse: {x: "e1/0.5 + 1.5"}
        lyapunov: "e1**2"
        domain: {e1: [-1, 1]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
