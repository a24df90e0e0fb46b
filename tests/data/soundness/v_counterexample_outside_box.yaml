# V = x**4 with y' = 0 on x in [0.25, 0.75], y in [0, 3]: V > 0 on the whole box, but the analyzer refutes V at x = 0, y = 1.5, outside the box ('V does not depend on y, so it is not positive definite')
# analyzer: lyapunov q: falsified (V not positive definite); V-dot = x**3*(-4*x + sin(y)); counterexample x=0, y=1.5 (V = 0); the equilibrium x = 0 lies outside its domain [0.25, 0.75]; V does not depend on y, so it is not positive definite in the state; list them in `free` to study the set where the other variables are at the equilibrium [0.47 s]
# REFUTED [counterexample outside the domain box] claim: falsified (V) at {'x': 0.0, 'y': 1.5}
#   refuting point: {'x': 0.0, 'y': 1.5}; box {'x': (0.25, 0.75), 'y': (0, 3)}
# audit: {"free": [], "breakpoints": {}, "registers": {}}
name: soundness
state: [x, y]
modes:
  q:
    flow: {x: "-x + 0.25*sin(y)", y: "0"}
    lyapunov: "x**4"
initial: {mode: q, state: {x: 0.5, y: 1.5}}
checks:
  lyapunov:
    domain: {x: [0.25, 0.75], y: [0, 3]}
    seconds: 0.3
    samples: 300
    max_boxes: 3000
    seed: 0
    methods: [interval]
