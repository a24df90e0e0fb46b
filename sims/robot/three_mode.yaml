name: robot-three-mode
description: >
  The paper's regularized automaton (Fig. 3b): a unicycle tracks the straight reference
  y = 0 (moving in +x at speed K) and meets two circular obstacles.  TT is the path
  following law of eq. (2), OA the Kim & Kim limit-cycle field around the active
  obstacle, GG the go-to-goal law of eq. (3) towards the point P_t where the reference
  leaves the circle of radius R_i + eps, and GO the final orientation correction of
  eq. (4) (v = 0) used when the robot reaches P_t before the MLF gate opens.
  Obstacle 1 lies above the reference and is avoided counter-clockwise, obstacle 2 lies
  below and is avoided clockwise (Fig. 8).  See sims/robot/README.md.

state: [x, y, theta]

parameters:
  # robot and trajectory tracking, eq. (2)
  K: 1.0            # reference speed [m/s]
  k1: 2.0           # lateral gain [1/m^2]
  k2: 1.5           # heading gain of TT (also the k2 of eqs. (3)/(4), as in the paper)
  # obstacle avoidance (Kim & Kim limit cycle)
  k_oa: 8.0         # heading gain on the limit-cycle field [1/s]
  mu: 1.0           # radial gain of the field [1/m^2]
  ff: 1.0           # 1: feedforward of d(theta_d)/dt in OA; 0: Kim & Kim's plain P heading law
  margin: 0.5       # safety margin: R_i = obstacle radius + margin [m]
  # go-to-goal, eq. (3)
  vmax: 1.5         # [m/s]
  k3: 5.0           # tanh slope [1/rad]
  eps: 1.0          # P_t lies on the circle of radius R_i + eps [m]
  dmin: 0.05        # "robot reached P_t": GG -> GO (eq. (4)) [m]
  clear: 0.5        # GG/GO -> TT only at distance >= R_i + clear from the obstacle [m]
  delta: 0.01       # MLF relaxation: V_TT(t_k) <= max(V_TT(t_{k-1}), delta)
  # obstacles (Fig. 8): centres and radii
  ox1: 10.0
  oy1: 0.4
  r1: 0.8
  ox2: 25.0
  oy2: -0.5
  r2: 1.0
  R1: r1 + margin   # influence (limit-cycle) radii
  R2: r2 + margin
  # P_t of each obstacle: where the reference y = 0 leaves the circle of radius R_i + eps
  xt1: ox1 + sqrt((R1 + eps)**2 - oy1**2)
  yt1: 0
  xt2: ox2 + sqrt((R2 + eps)**2 - oy2**2)
  yt2: 0
  # initial state
  x0: 0.0
  y0: 0.8
  theta0: 0.0

registers:            # defaults are placeholders: `initial.registers` and resets set them
  ox: -100          # centre, influence radius and direction (+1 ccw, -1 cw) of the
  oy: 0             # obstacle being avoided: set by the TT -> OA resets
  Ri: 1
  dir: 1
  xt: 0             # the point P_t of that obstacle (GG's goal)
  yt: 0
  VTT_last: 0       # V_TT at the last switch into TT (the MLF switch-in value)

let:
  # --- Frenet / error coordinates for the straight reference y = 0, theta_ref = 0
  e: y                          # lateral error, positive to the left of the reference
  th: wrap(theta)               # heading error theta_tilde = wrap(theta - theta_ref)
  V_TT: k1*e**2/2 + th**2/2
  omega_TT: -k1*K*e*sinc(th) - k2*abs(K)*th          # eq. (2) with c(s) = 0
  # --- limit-cycle field of Kim & Kim around the active obstacle
  xr: x - ox
  yr: y - oy
  D: hypot(xr, yr)                                     # distance robot - obstacle centre
  g: mu*(Ri**2 - xr**2 - yr**2)
  fx: -dir*yr + xr*g
  fy: dir*xr + yr*g
  theta_d: atan2(fy, fx)                               # heading of the field
  vx: K*cos(theta)
  vy: K*sin(theta)
  gdot: -2*mu*(xr*vx + yr*vy)
  fxdot: -dir*vy + vx*g + xr*gdot
  fydot: dir*vx + vy*g + yr*gdot
  theta_d_dot: (fx*fydot - fy*fxdot)/(fx**2 + fy**2)   # feedforward d(theta_d)/dt
  e_oa: wrap(theta_d - theta)                          # OA heading error
  V_OA: e_oa**2/2
  omega_OA: k_oa*e_oa + ff*theta_d_dot
  # --- go-to-goal towards P_t = (xt, yt), eq. (3); Fig. 4
  dxg: xt - x
  dyg: yt - y
  d: hypot(dxg, dyg)                                   # robot - P_t distance
  thR: wrap(atan2(dyg, dxg) - theta)                   # theta_tilde_R (eq. (5): thR' = v sin(thR)/d - omega)
  v_GG: vmax*d*cos(thR)/(1 + d)
  omega_GG: vmax/(1 + d)*cos(thR)*sin(thR) + k2*tanh(k3*thR)
  V_GG: thR**2/2 + d**2/2
  V_GO: th**2/2
  # --- switching functions
  tangency: dxg*xr + dyg*yr          # (P_t - p).(p - C): crosses 0 upward at P_e
  gate: max(V_TT - max(VTT_last, delta), Ri + clear - D)   # <= 0: MLF gate open, clear of the obstacle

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
  GG:
    flow:
      x: v_GG*cos(theta)
      y: v_GG*sin(theta)
      theta: omega_GG
    lyapunov: V_GG
  GO:
    flow:
      x: 0
      y: 0
      theta: -k2*tanh(k3*th)       # eq. (4): omega = k2 tanh(k3 (theta_ref - theta))
    lyapunov: V_GO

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
      xt: xt1
      yt: yt1
  - name: TT->OA#2
    from: TT
    to: OA
    when: hypot(x - ox2, y - oy2) <= R2
    reset:
      ox: ox2
      oy: oy2
      Ri: R2
      dir: where(cos(theta)*(oy2 - y) - sin(theta)*(ox2 - x) >= 0, 1, -1)
      xt: xt2
      yt: yt2
  - name: OA->GG
    from: OA
    to: GG
    when: tangency >= 0
  - name: GG->TT
    from: GG
    to: TT
    when: gate <= 0
    reset:
      VTT_last: V_TT
  - name: GG->GO
    from: GG
    to: GO
    when: d <= dmin
  - name: GO->TT
    from: GO
    to: TT
    when: gate <= 0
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
    xt: xt1
    yt: yt1
    VTT_last: V_TT

simulation:
  horizon: 40
  max_jumps: 1000
  # Dormand-Prince 8(5,3) at rtol 1e-9: about 250 steps per 40 s run where
  # dopri5 takes 1200 at the same tolerance (docs/FORMAT.md, simulation).
  method: dop853
  rtol: 1.0e-9
  atol: 1.0e-12

scenario:
  state:
    y: uniform(-0.8, 0.8)
    theta: uniform(-0.3, 0.3)
  parameters:
    oy1: uniform(0.2, 0.6)
    oy2: uniform(-0.7, -0.3)

checks:
  lyapunov:
    modes: [TT, OA, GG, GO]
    # Trajectory tracking and the final turn stabilise sets, not points: V_TT says
    # nothing of the progress x along the reference, V_GO nothing of the position.
    free:
      TT: [x]
      GO: [x, y]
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
      GG:
        x: [9, 14]
        y: [-2, 2]
        theta: [-3.14, 3.14]
        xt: [12.265, 12.265]
        yt: [0, 0]
      GO:
        x: [12, 12.5]
        y: [-0.05, 0.05]
        theta: [-3, 3]
    # The paper proves GG in the robot-target frame (d, thR) and OA in the heading
    # error of the limit-cycle field; the analyzer derives the error dynamics by the
    # chain rule and proves in them (docs/lyapunov.md).
    coordinates:
      GG:
        error: {d: d, thR: thR}
        inverse: {x: xt - d*cos(theta + thR), y: yt - d*sin(theta + thR)}
        domain: {d: [0, 4], thR: [-3, 3]}
      OA:
        error: {e_oa: e_oa}
        domain: {e_oa: [-3.1, 3.1]}
  mlf:
    samples: 1000
    horizon: 40
    seed: 0
    confidence: 0.95
    modes: [TT]
    relax: 0.01          # = delta
  zeno:
    samples: 20
    horizon: 40
  convergence:
    mode: GG
    target: "d <= dmin"
    samples: 200
    horizon: 40

plot:
  xy: [x, y]
  circles:
    - {x: ox1, y: oy1, r: r1, label: obstacle 1}
    - {x: ox1, y: oy1, r: R1}            # influence circle R1
    - {x: ox2, y: oy2, r: r2, label: obstacle 2}
    - {x: ox2, y: oy2, r: R2}            # influence circle R2
