# A ball dropped from height h0 with restitution e: Zeno.  Jump times
# t_1 = sqrt(2 h0/g), t_{k+1} = t_k + 2 e^k v1/g with v1 = sqrt(2 g h0); the Zeno time is
# t_Z = t_1 + 2 e v1/(g (1 - e)).  No invariant: after t_Z the simulated ball leaks
# through the floor (numerically), the accumulation is seen in the jumps before t_Z.
name: checks-bouncing-ball
state: [h, v]
parameters: {g: 9.81, e: 0.8, h0: 10.0}
let:
  E: v**2/2 + g*h
modes:
  fall:
    flow: {h: v, v: -g}
    lyapunov: E
transitions:
  - name: bounce
    from: fall
    to: fall
    when: h <= 0
    provided: v < 0
    reset: {v: -e*v}
initial:
  mode: fall
  state: {h: h0, v: 0}
simulation: {horizon: 20, max_jumps: 500}
checks:
  zeno: {horizon: 20}
