name: robot-hard-switching
description: >
  The paper's naive automaton (Fig. 3a): trajectory tracking (eq. (2)) and Kim & Kim
  limit-cycle obstacle avoidance with hard switches on the distance to the obstacle only,
  TT -> OA when D <= R_i and OA -> TT when D > R_i.  Same robot, reference (y = 0),
  obstacles and initial state as three_mode.yaml.  After the robot has passed an
  obstacle, TT steers it back into the influence circle and the two controllers switch
  again and again (Figs. 6 and 7); V_TT at the switches into TT does not decrease, so
  the MLF switch-in condition fails.  See sims/robot/README.md.

state: [x, y, theta]

parameters:
  K: 1.0            # reference speed [m/s]
  k1: 2.0           # lateral gain of TT [1/m^2]
  k2: 1.5           # heading gain of TT
  k_oa: 8.0         # heading gain on the limit-cycle field [1/s]
  mu: 1.0           # radial gain of the field [1/m^2]
  ff: 0.0           # 0: Kim & Kim's plain P heading law (see README: with ff = 1 the robot never leaves OA)
  margin: 0.5       # R_i = obstacle radius + margin [m]
  delta: 0.01       # the MLF relaxation used by checks.mlf (same as three_mode.yaml)
  ox1: 10.0
  oy1: 0.4
  r1: 0.8
  ox2: 25.0
  oy2: -0.5
  r2: 1.0
  R1: r1 + margin
  R2: r2 + margin
  x0: 0.0
  y0: 0.8
  theta0: 0.0

registers:            # defaults are placeholders: `initial.registers` and resets set them
  ox: -100          # centre, influence radius and direction (+1 ccw, -1 cw) of the
  oy: 0             # obstacle being avoided: set by the TT -> OA resets
  Ri: 1
  dir: 1
  VTT_last: 0       # V_TT at the last switch into TT (for plots; checks.mlf recomputes it)

let:
  e: y                          # lateral error (reference y = 0, theta_ref = 0)
  th: wrap(theta)               # heading error theta_tilde
  V_TT: k1*e**2/2 + th**2/2
  omega_TT: -k1*K*e*sinc(th) - k2*abs(K)*th          # eq. (2) with c(s) = 0
  xr: x - ox
  yr: y - oy
  D: hypot(xr, yr)
  g: mu*(Ri**2 - xr**2 - yr**2)
  fx: -dir*yr + xr*g
  fy: dir*xr + yr*g
  theta_d: atan2(fy, fx)
  vx: K*cos(theta)
  vy: K*sin(theta)
  gdot: -2*mu*(xr*vx + yr*vy)
  fxdot: -dir*vy + vx*g + xr*gdot
  fydot: dir*vx + vy*g + yr*gdot
  theta_d_dot: (fx*fydot - fy*fxdot)/(fx**2 + fy**2)
  e_oa: wrap(theta_d - theta)
  V_OA: e_oa**2/2
  omega_OA: k_oa*e_oa + ff*theta_d_dot

modes:
  TT:
    flow:
      x: K*cos(theta)
      y: K*sin(theta)
      theta: omega_TT
    lyapunov: V_TT
  OA:
    flow:
      x: K*cos(theta)
      y: K*sin(theta)
      theta: omega_OA
    lyapunov: V_OA

transitions:
  - name: TT->OA#1
    from: TT
    to: OA
    when: hypot(x - ox1, y - oy1) <= R1
    reset:
      ox: ox1
      oy: oy1
      Ri: R1
      dir: where(cos(theta)*(oy1 - y) - sin(theta)*(ox1 - x) >= 0, 1, -1)
  - name: TT->OA#2
    from: TT
    to: OA
    when: hypot(x - ox2, y - oy2) <= R2
    reset:
      ox: ox2
      oy: oy2
      Ri: R2
      dir: where(cos(theta)*(oy2 - y) - sin(theta)*(ox2 - x) >= 0, 1, -1)
  - name: OA->TT
    from: OA
    to: TT
    when: D > Ri
    reset:
      VTT_last: V_TT

initial:
  mode: TT
  state:
    x: x0
    y: y0
    theta: theta0
  registers:
    ox: ox1
    oy: oy1
    Ri: R1
    dir: 1
    VTT_last: V_TT

simulation:
  horizon: 40
  max_jumps: 2000

scenario:
  state:
    y: uniform(-0.8, 0.8)
    theta: uniform(-0.3, 0.3)
  parameters:
    oy1: uniform(0.2, 0.6)
    oy2: uniform(-0.7, -0.3)

# The paper's hard switches are the counter-example it improves on: every check below
# has the outcome the paper reports, recorded with `expect:` (docs/checks.md, Expected
# verdicts), so `verify check` exits 0 when they come and 1 when anything else does.
checks:
  lyapunov:
    modes: [TT, OA]
    # V_OA = e_oa^2/2 in the state variables: V-dot > 0 near the obstacle's centre,
    # where the plain limit-cycle heading field is singular -- falsified, with the
    # counterexample re-evaluated
    expect: {TT: proved, OA: falsified}
    # Trajectory tracking stabilises the set {y = 0, theta = 0}: V_TT says nothing of
    # the progress x along the reference.
    free:
      TT: [x]
    domains:
      TT:
        x: [-5, 45]
        y: [-2, 2]
        theta: [-3, 3]
      OA:
        x: [7, 13]
        y: [-2.6, 3.4]
        theta: [-3.14, 3.14]
        ox: [10, 10]
        oy: [0.4, 0.4]
        Ri: [1.3, 1.3]
        dir: [1, 1]
  mlf:
    samples: 200
    horizon: 40
    seed: 0
    confidence: 0.95
    modes: [TT]
    relax: 0.01          # = delta
    expect: fail         # the switch-in condition fails (Fig. 7)
  zeno:
    samples: 5
    horizon: 40
    expect: chatter      # the switches chatter on D = R_2 (Fig. 6)

plot:
  xy: [x, y]
  circles:
    - {x: ox1, y: oy1, r: r1, label: obstacle 1}
    - {x: ox1, y: oy1, r: R1}            # influence circle R1
    - {x: ox2, y: oy2, r: r2, label: obstacle 2}
    - {x: ox2, y: oy2, r: R2}            # influence circle R2
