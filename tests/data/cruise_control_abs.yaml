# Cruise control: speed v tracks vref under a proportional loop; the speed error
# e = v - vref obeys e' = -k e = -0.25 e, from e(0) ~ uniform(-15, 15) m/s.
# Target |e| <= 0.1: reached at T = ln(|e0|/0.1)/k <= ln(150)/0.25 = 20.04 s.
# V = e^2 gives V' = -2k V exactly (rate 0.5): the exponential rate proof certifies
# T <= ln(V0/0.01)/alpha.  Its verdict once depended on PYTHONHASHSEED (the order of
# a set of sympy symbols decided the random samples and the bisection order, and a
# wall-clock budget cut the proofs short).
name: cruise-control-abs
state: [v]
parameters: {vref: 20, k: 0.25}
let:
  e: v - vref
modes:
  cruise:
    flow: {v: -k*e}
    lyapunov: e**2
initial: {mode: cruise, state: {v: 30}}
scenario:
  state:
    v: uniform(5, 35)
simulation: {horizon: 60}
checks:
  convergence: {mode: cruise, target: "abs(e) <= 0.1", samples: 50, horizon: 60}
