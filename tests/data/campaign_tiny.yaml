# A one-mode automaton whose runs are cheap (about 0.3 ms each with the MLF check):
# the campaign of the fault, checkpoint and cluster tests and of benchmarks/cluster.py.
name: tiny
state: [x]
modes:
  q:
    flow: {x: -x}
    lyapunov: x**2
initial:
  mode: q
  state: {x: 1}
scenario:
  state:
    x: uniform(0.5, 1.5)
simulation: {horizon: 2}
checks:
  mlf: {samples: 100}
