name: robot-circular
description: >
  The three-mode architecture (Fig. 3b) on a circular reference: centre (0, 0), radius
  Rc, travelled counter-clockwise at speed K, curvature c = 1/Rc.  TT is eq. (2) with the
  curvature term c v cos(theta_tilde)/(1 - e c); the singular set e = 1/c is the centre
  of the circle, kept away by TT's invariant.  Obstacle 1 lies inside the circle (to the
  robot's left) and is avoided counter-clockwise, obstacle 2 outside (to its right) and
  is avoided clockwise.  OA, GG, GO and the guards are those of three_mode.yaml; P_t is
  where the reference circle meets the circle of radius R_i + eps, ahead of the robot.
  See sims/robot/README.md.

state: [x, y, theta]

parameters:
  # reference circle
  Rc: 8.0           # radius [m]
  c: 1/Rc           # curvature c(s) [1/m]
  sing_margin: 0.5  # TT invariant 1 - e c > sing_margin, i.e. |p| > sing_margin*Rc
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
  # obstacles: polar angle a_i on the reference, radial offset d_i (< 0: inside)
  a1: pi/3
  d1: -0.4
  r1: 0.8
  a2: 7*pi/6
  d2: 0.5
  r2: 1.0
  ox1: (Rc + d1)*cos(a1)
  oy1: (Rc + d1)*sin(a1)
  ox2: (Rc + d2)*cos(a2)
  oy2: (Rc + d2)*sin(a2)
  R1: r1 + margin   # influence (limit-cycle) radii
  R2: r2 + margin
  # P_t of each obstacle: the point of the reference circle at distance R_i + eps from
  # the obstacle centre, ahead of it (law of cosines for the polar angle b_i past a_i)
  b1: acos((Rc**2 + (Rc + d1)**2 - (R1 + eps)**2)/(2*Rc*(Rc + d1)))
  xt1: Rc*cos(a1 + b1)
  yt1: Rc*sin(a1 + b1)
  b2: acos((Rc**2 + (Rc + d2)**2 - (R2 + eps)**2)/(2*Rc*(Rc + d2)))
  xt2: Rc*cos(a2 + b2)
  yt2: Rc*sin(a2 + b2)
  # initial state: on the ray of polar angle 0, lateral error e0, heading error th0
  e0: 0.8
  th0: 0.0
  x0: Rc - e0
  y0: 0.0
  theta0: pi/2 + th0

registers:            # defaults are placeholders: `initial.registers` and resets set them
  ox: -100          # centre, influence radius and direction (+1 ccw, -1 cw) of the
  oy: 0             # obstacle being avoided: set by the TT -> OA resets
  Ri: 1
  dir: 1
  xt: 0             # the point P_t of that obstacle (GG's goal)
  yt: 0
  VTT_last: 0       # V_TT at the last switch into TT (the MLF switch-in value)

let:
  # --- Frenet / error coordinates for the circle |p| = Rc travelled counter-clockwise:
  # the Frenet normal points to the centre, so e (positive to the left) is Rc - |p|;
  # the reference heading at the robot's projection is atan2(y, x) + pi/2.
  rho: hypot(x, y)
  e: Rc - rho
  th: wrap(theta - atan2(y, x) - pi/2)
  V_TT: k1*e**2/2 + th**2/2
  omega_TT: -k1*K*e*sinc(th) - k2*abs(K)*th + c*K*cos(th)/(1 - e*c)   # eq. (2)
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
    invariant: 1 - e*c > sing_margin     # keep clear of the singular set e = 1/c (the centre)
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
      theta: -k2*tanh(k3*th)       # eq. (4); v = 0 so theta_ref is constant here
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
  horizon: 45
  max_jumps: 1000

scenario:
  state:
    x: uniform(Rc - 0.8, Rc + 0.8)
    theta: uniform(pi/2 - 0.3, pi/2 + 0.3)
  parameters:
    d1: uniform(-0.6, -0.2)
    d2: uniform(0.3, 0.7)

checks:
  lyapunov:
    modes: [TT, OA, GG, GO]
    domains:
      TT:
        x: [4, 12]
        y: [-3, 3]
        theta: [-1.5, 4.6]
      OA:
        x: [2.2, 5.2]
        y: [4.9, 7.9]
        theta: [-3.14, 3.14]
        ox: [3.8, 3.8]
        oy: [6.5818, 6.5818]
        Ri: [1.3, 1.3]
        dir: [1, 1]
      GG:
        x: [1.5, 4]
        y: [6.5, 8.5]
        theta: [-3.14, 3.14]
        xt: [1.8401, 1.8401]
        yt: [7.7855, 7.7855]
      GO:
        x: [1.79, 1.89]
        y: [7.73, 7.83]
        theta: [-3, 3]
    # Error coordinates (docs/lyapunov.md): TT in the Frenet frame of the circle, with
    # the polar angle phi completing the inverse; GG in (d, thR); OA in its heading
    # error.
    coordinates:
      TT:
        error: {e: e, th: th, phi: "atan2(y, x)"}
        inverse:
          x: (Rc - e)*cos(phi)
          y: (Rc - e)*sin(phi)
          theta: th + phi + pi/2
        domain: {e: [-1, 1], th: [-3, 3], phi: [-3.1, 3.1]}
        free: [phi]
      GG:
        error: {d: d, thR: thR}
        inverse: {x: xt - d*cos(theta + thR), y: yt - d*sin(theta + thR)}
        domain: {d: [0, 4], thR: [-3, 3]}
      OA:
        error: {e_oa: e_oa}
        domain: {e_oa: [-3.1, 3.1]}
      GO:                  # turning on the spot: only the heading error th matters
        error: {e: e, th: th, phi: "atan2(y, x)"}
        inverse:
          x: (Rc - e)*cos(phi)
          y: (Rc - e)*sin(phi)
          theta: th + phi + pi/2
        domain: {e: [-0.1, 0.1], th: [-3, 3], phi: [-3.1, 3.1]}
        free: [e, phi]
  mlf:
    samples: 1000
    horizon: 45
    seed: 0
    confidence: 0.95
    modes: [TT]
    relax: 0.01          # = delta
  zeno:
    samples: 20
    horizon: 45
  convergence:
    mode: GG
    target: "d <= dmin"
    samples: 200
    horizon: 45

plot:
  xy: [x, y]
  circles:
    - {x: 0, y: 0, r: Rc, label: reference trajectory}
    - {x: ox1, y: oy1, r: r1, label: obstacle 1}
    - {x: ox1, y: oy1, r: R1}            # influence circle R1
    - {x: ox2, y: oy2, r: r2, label: obstacle 2}
    - {x: ox2, y: oy2, r: R2}            # influence circle R2
