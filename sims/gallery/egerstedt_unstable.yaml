# Two stable modes switched unstably: the same two modes as egerstedt_stable.yaml
# (M. Egerstedt, "Control of Mobile Robots", lecture "A Counter-Example"; Branicky,
# IEEE TAC 43(4), 1998; Liberzon, "Switching in Systems and Control", Sec. 1.1.2),
#   A1 = [-eps 1; -2 -eps],  A2 = [-eps 2; -1 -eps],  eps = 0.1,
# with hybrid automaton 2: mode 1 -> mode 2 when x1 crosses 0, mode 2 -> mode 1 when
# x2 crosses 0.  Mode 2 holds on x1 x2 > 0, mode 1 on x1 x2 < 0.
#
# Known answer: unstable, although every mode is stable: each quarter turn runs
# along the steeper ellipse and |x| is multiplied by 2 exp(-eps pi/sqrt 2) = 1.60 per
# half turn (two switches, 2.221 s): about 70 after 20 s, 4e4 after 50 s (the figure
# is drawn on a log scale).  V1 and V2 still decrease in their own modes (lyapunov: proved for m1
# and m2), but at every switch the new mode's V is twice the old one, so Branicky's
# condition fails.  `verify check` gives lyapunov: proved for m1 and m2, unknown for
# multiple(m1,m2) (no multiple Lyapunov certificate: there is none), mlf: fail with a
# switch-in violation in the first run (the expected failure), zeno: pass.
name: egerstedt-unstable
description: Egerstedt's two stable linear modes switched so that the origin is unstable.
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
  - {from: m1, to: m2, when: x1 == 0}       # the line x1 = 0, crossed either way
  - {from: m2, to: m1, when: x2 == 0}
initial:
  mode: m2
  state: {x1: 0, x2: 1}
scenario:
  state:
    x1: uniform(0.01, 1)
    x2: uniform(0.01, 1)
simulation: {horizon: 50}
checks:
  lyapunov:
    domain: {x1: [-1, 1], x2: [-1, 1]}
    switched: multiple
  mlf: {samples: 200, horizon: 20, expect: fail}   # switching makes it unstable
  zeno: {samples: 5, horizon: 20}
