# Two stable modes switched stably: M. Egerstedt, "Control of Mobile Robots"
# (Georgia Tech, Coursera), module on hybrid systems, lecture "A Counter-Example"
# (after the classic example of Branicky, IEEE TAC 43(4), 1998, and Liberzon,
# "Switching in Systems and Control", 2003, Sec. 1.1.2).
#   A1 = [-eps 1; -2 -eps],  A2 = [-eps 2; -1 -eps],  eps = 0.1:
# both modes are stable (eigenvalues -eps +- 1.414j) with V1 = 2 x1^2 + x2^2 and
# V2 = x1^2 + 2 x2^2 (V1' = -2 eps V1, V2' = -2 eps V2).
# Hybrid automaton 1: mode 1 -> mode 2 when x2 crosses 0, mode 2 -> mode 1 when x1
# crosses 0.  From (0, 1) both modes turn clockwise, so mode 1 holds on x1 x2 > 0
# and mode 2 on x1 x2 < 0; a switch every pi/(2 sqrt 2) = 1.111 s.
#
# Known answer: asymptotically stable; |x| is multiplied by 0.5 exp(-eps pi/sqrt 2)
# = 0.40 per half turn (two switches, 2.221 s; each quarter turn runs along the
# flatter ellipse): about 3e-4 after 20 s.  Each V_q
# decreases in its mode (lyapunov: proved), V2 <= V1 on the switching ray x2 = 0
# and V1 <= V2 on x1 = 0 (Branicky's condition holds; switched: multiple proved).
# `verify check` gives lyapunov: proved for m1, m2 and multiple(m1,m2), mlf: pass,
# zeno: pass (no Zeno, dwell 1.111 s).  The unstable twin is egerstedt_unstable.yaml.
name: egerstedt-stable
description: Egerstedt's two stable linear modes switched so that the origin is stable.
state: [x1, x2]
parameters: {eps: 0.1}
modes:
  m1:
    flow: {x1: -eps*x1 + x2, x2: -2*x1 - eps*x2}
    lyapunov: 2*x1**2 + x2**2
  m2:
    flow: {x1: -eps*x1 + 2*x2, x2: -x1 - eps*x2}
    lyapunov: x1**2 + 2*x2**2
transitions:
  - {from: m1, to: m2, when: x2 == 0}       # the line x2 = 0, crossed either way
  - {from: m2, to: m1, when: x1 == 0}
initial:
  mode: m1
  state: {x1: 0, x2: 1}
scenario:
  state:
    x1: uniform(0.01, 1)
    x2: uniform(0.01, 1)
simulation: {horizon: 20}
checks:
  lyapunov:
    domain: {x1: [-1, 1], x2: [-1, 1]}
    switched: multiple
  mlf: {samples: 200, horizon: 20}
  zeno: {samples: 5, horizon: 20}
