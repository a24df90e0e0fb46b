# the mode's invariant x >= 0.25 excludes x < 0 where V-dot > 0; the analyzer reports its counterexample outside the invariant
# analyzer: lyapunov q: falsified (V-dot > 0 somewhere); V-dot = 2*x*(x - 2*Max(0, x)); counterexample x=-1 (V-dot = 2) [0.32 s]
# REFUTED [counterexample outside the invariant] claim: falsified (Vdot) at {'x': -1.0}
#   refuting point: {'x': -1.0}; invariant x >= 0.25
# audit: {"free": [], "breakpoints": {}}
name: soundness
state: [x]
modes:
  q:
    flow: {x: "x - 2*max(x, 0)"}
    lyapunov: "x**2"
    invariant: "x >= 0.25"
initial: {mode: q, state: {x: 0.25}}
checks:
  lyapunov:
    domain: {x: [-1, 1]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
