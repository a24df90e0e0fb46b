# e1 = -(x + 0.5) without an inverse: the error dynamics keep x (treated as free over [-1, 1]); the counterexample pairs e1 and x that no state has (e1 = 2 needs x = -2.5), and the true V-dot = -4*e1*tanh(e1) < 0 everywhere
# analyzer: lyapunov q: falsified (V-dot > 0 somewhere); V-dot = 4*e1*tanh(x + 0.5); counterexample e1=2, x=1 (V-dot = 7.24) [0.31 s]
# REFUTED [counterexample is not a state (e != phi(x))] claim: falsified (Vdot) at {'e1': 2.0, 'x': 1.0}
#   refuting point: {'e1': 2.0, 'x': 1.0}; e1 = 2.0 but phi = -1.5 at {'x': mpf('1.0')}
# audit: {"free": [], "breakpoints": {}, "true_inverse": {"x": "-e1 - 0.5"}}
name: soundness
state: [x]
modes:
  q:
    flow: {x: "-tanh(x + 0.5)"}
    lyapunov: "2*(-(x + 0.5))**2"
initial: {mode: q, state: {x: 0}}
checks:
  lyapunov:
    coordinates:
      q:
        error: {e1: "-(x + 0.5)"}
        lyapunov: "2*e1**2"
        domain: {e1: [-2, 2]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
