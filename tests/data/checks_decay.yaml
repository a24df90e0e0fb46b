# x' = -k x from x0: reaches x <= xf at T = ln(x0/xf)/k exactly; V = x^2/2 reaches
# V <= Vf at ln(V0/Vf)/(2k).  Rate inequalities: x' <= -k xf above xf (linear),
# V' = -2k V (exponential).
name: checks-decay
state: [x]
parameters: {k: 0.5, x0: 2.0, xf: 0.1}
modes:
  decay:
    flow: {x: -k*x}
    lyapunov: x**2/2
  done:
    flow: {x: 0}
transitions:
  - {name: finish, from: decay, to: done, when: x <= xf}
initial:
  mode: decay
  state: {x: x0}
scenario:
  state:
    x: uniform(1, 3)
  parameters:
    k: uniform(0.4, 0.6)
simulation: {horizon: 20}
checks:
  convergence: {mode: decay, target: "x <= xf", samples: 20, horizon: 20}
