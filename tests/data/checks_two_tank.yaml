# The two-tank Zeno automaton (Johansson, Egerstedt, Lygeros, Sastry 1999, ref. [7] of
# the paper): inflow w to one tank at a time, outflows v1, v2; the inflow is moved to
# tank 2 when x2 <= r2 and to tank 1 when x1 <= r1.  With max(v1, v2) < w < v1 + v2
# the total volume falls at v1 + v2 - w in both modes and the switches accumulate at
# t_Z = (x1(0) + x2(0) - r1 - r2)/(v1 + v2 - w)   (tests/test_zeno.py derives it).
name: checks-two-tank
state: [x1, x2]
parameters: {w: 0.75, v1: 0.5, v2: 0.6, r1: 0.0, r2: 0.0, x10: 1.0, x20: 1.0}
modes:
  q1:
    flow: {x1: w - v1, x2: -v2}
  q2:
    flow: {x1: -v1, x2: w - v2}
transitions:
  - {name: to_q2, from: q1, to: q2, when: x2 <= r2}
  - {name: to_q1, from: q2, to: q1, when: x1 <= r1}
initial:
  mode: q1
  state: {x1: x10, x2: x20}
simulation: {horizon: 10, max_jumps: 400}
checks:
  zeno: {horizon: 10}
