"""Figures 6-9 of the paper regenerated from the simulator, and the Monte-Carlo plots.

matplotlib's object API with the Agg canvas (no pyplot, no global backend change).

* ``fig6_hard_switching_path.png``: the path under hard switches, obstacles, their
  influence circles, the reference line, and the enlarged area where the robot chatters;
* ``fig7_hard_switching_lyapunov.png``: V_TT and V_OA over time (solid while active,
  dashed while not) with the switching indicator (1 TT, 2 OA);
* ``fig8_three_mode_path.png``: the path of the three-mode architecture with P_e, P_t,
  the virtual circles R_i + eps and the enlarged area around the first obstacle;
* ``fig9a_active_lyapunov.png`` ... ``fig9e_angular_error.png`` and
  ``fig9_three_mode_lyapunov.png`` (all five panels): (a) the active controller's
  Lyapunov function with the switch moments, (b) V_TT with t0, t1, t2, (c) the switching
  indicator (0 go-to-goal, 1 tracking, 2 avoidance), (d) the lateral error e, (e) the
  angular error theta~;
* ``circular_path.png`` (the circular reference), ``mc_rates.png`` and ``mc_tf.png``
  (beyond the paper).
"""
from __future__ import annotations

__all__ = ["MODE_COLORS", "MODE_LABELS", "fig6", "fig7", "fig8", "fig9", "fig_circular",
           "fig_mc_rates", "fig_mc_tf", "make_figures"]

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, ConnectionPatch, Rectangle

from sims.robot import geometry

from .simulations import INDICATOR, Run, lyapunov_segments, path, switch_ins

#: Colour of each controller.
MODE_COLORS = {"TT": "tab:blue", "OA": "tab:red", "GG": "tab:green", "GO": "tab:purple"}
#: Legend text of each controller.
MODE_LABELS = {"TT": "trajectory tracking (TT)", "OA": "obstacle avoidance (OA)",
               "GG": "go-to-goal (GG)", "GO": "orientation correction (eq. (4))"}
DPI = 130


def _save(fig: Figure, out: Path, name: str) -> Path:
    FigureCanvasAgg(fig)
    target = out / name
    fig.savefig(target, dpi=DPI)
    return target


def _segments_by_mode(run: Run, per_step: int = 8):
    for seg in run.trace.segments:
        t, x = seg.sample(per_step)
        yield seg, t, x


# ------------------------------------------------------------------ paths
def _obstacles(run: Run) -> list[dict]:
    out = []
    for i in (1, 2):
        o = {k: run.param(f"{k}{i}") for k in ("ox", "oy", "r", "R")}
        if "eps" in run.automaton.parameter_dict:
            o["eps"] = run.param("eps")
            o["xt"], o["yt"] = run.param(f"xt{i}"), run.param(f"yt{i}")
        out.append(o)
    return out


def _draw_scene(ax, run: Run, reference: str = "line", xlim=None) -> None:
    """Reference, obstacles, influence circles (and R_i + eps, P_t, P_e), the path."""
    if reference == "line":
        lo, hi = xlim if xlim else (-2, 42)
        ax.plot([lo, hi], [0, 0], color="k", lw=0.9, ls="-.", label="reference trajectory")
    else:
        rc = run.param("Rc")
        ax.add_patch(Circle((0, 0), rc, fill=False, color="k", lw=0.9, ls="-.",
                            label="reference trajectory"))
    dirs = {}
    for jp in run.trace.jumps:
        if jp.transition.startswith("TT->OA#"):
            dirs.setdefault(int(jp.transition.split("#")[1]),
                            jp.registers_after[run.automaton.registers.index("dir")])
    for i, o in enumerate(_obstacles(run), start=1):
        ax.add_patch(Circle((o["ox"], o["oy"]), o["r"], color="0.55", alpha=0.8, lw=0,
                            label="obstacle" if i == 1 else None))
        ax.add_patch(Circle((o["ox"], o["oy"]), o["R"], fill=False, color="0.3", ls="--",
                            lw=0.9, label="influence circle $R_i$" if i == 1 else None))
        ax.annotate(f"{i}", (o["ox"], o["oy"]), ha="center", va="center", fontsize=8,
                    color="white")
        if "eps" in o:
            ax.add_patch(Circle((o["ox"], o["oy"]), o["R"] + o["eps"], fill=False,
                                color="0.5", ls=":", lw=0.8,
                                label=r"virtual circle $R_i+\epsilon$" if i == 1 else None))
            ax.plot(o["xt"], o["yt"], "kx", ms=6, mew=1.5,
                    label="$P_t$ (go-to-goal target)" if i == 1 else None)
            if i in dirs:
                xe, ye = geometry.tangent_point(o["ox"], o["oy"], o["R"], o["xt"], o["yt"],
                                                dirs[i])
                ax.plot(xe, ye, "k^", ms=5, label="$P_e$ (end of avoidance)" if i == 1 else None)
    seen = set()
    for seg, t, x in _segments_by_mode(run):
        lab = MODE_LABELS[seg.mode] if seg.mode not in seen else None
        seen.add(seg.mode)
        ax.plot(x[:, 0], x[:, 1], color=MODE_COLORS[seg.mode], lw=1.4, label=lab,
                solid_capstyle="round")
    js = np.array([jp.after[:2] for jp in run.trace.jumps]) if run.trace.jumps else None
    if js is not None:
        ax.plot(js[:, 0], js[:, 1], "o", ms=2.5, color="k", label="switch")
    x0 = run.trace.segments[0].x[0]
    ax.plot(x0[0], x0[1], "ks", ms=4, label="start")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3, lw=0.5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _surface_panel(ax, run: Run, obstacle: int) -> None:
    """D - R_i [mm] along the passage of ``obstacle``: the switching surface, enlarged."""
    o = _obstacles(run)[obstacle - 1]
    jumps = [jp for jp in run.trace.jumps]
    name = f"TT->OA#{obstacle}"
    t_first = next(jp.t for jp in jumps if jp.transition == name)
    later = [jp.t for jp in jumps if jp.t >= t_first]
    t0, t1 = t_first - 0.3, max(later) + 0.4
    seen = set()
    for seg, t, x in _segments_by_mode(run, 16):
        keep = (t >= t0) & (t <= t1)
        if not keep.any():
            continue
        dist = (np.hypot(x[keep, 0] - o["ox"], x[keep, 1] - o["oy"]) - o["R"]) * 1e3
        ax.plot(x[keep, 0], dist, color=MODE_COLORS[seg.mode], lw=1.2,
                label=MODE_LABELS[seg.mode] if seg.mode not in seen else None)
        seen.add(seg.mode)
    pts = np.array([jp.after[:2] for jp in jumps if t0 <= jp.t <= t1])
    ax.plot(pts[:, 0], (np.hypot(pts[:, 0] - o["ox"], pts[:, 1] - o["oy"]) - o["R"]) * 1e3,
            "o", ms=2.5, color="k")
    ax.axhline(0, color="0.3", ls="--", lw=0.9)
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_ylim(-300, 300)
    ax.set_xlabel("x [m]")
    ax.set_ylabel(r"$D - R_%d$ [mm] (symlog)" % obstacle)
    ax.set_title(f"enlarged further: distance to influence circle {obstacle}\n"
                 f"(the switching surface D = R_{obstacle}, dashed)", fontsize=9)
    ax.grid(alpha=0.3, lw=0.5)


def _path_figure(run: Run, box: tuple[float, float, float, float], title: str,
                 xlim, ylim, reference: str = "line", surface: int | None = None) -> Figure:
    ncols = 2 if surface is None else 3
    fig = Figure(figsize=(14 if surface is None else 16, 4.1), layout="constrained")
    gs = fig.add_gridspec(1, ncols, width_ratios=[2.7, 1, 1.3][:ncols])
    ax, az = fig.add_subplot(gs[0]), fig.add_subplot(gs[1])
    _draw_scene(ax, run, reference, xlim)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    _draw_scene(az, run, reference, xlim)
    az.set_xlim(box[0], box[1])
    az.set_ylim(box[2], box[3])
    az.set_title("enlarged area", fontsize=10)
    if surface is not None:
        _surface_panel(fig.add_subplot(gs[2]), run, surface)
    ax.set_title(title, fontsize=11)
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", fontsize=8, ncol=6)
    # the zoom's final limits (equal aspect may widen them), then the frame and links
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    (x0, x1), (y0, y1) = az.get_xlim(), az.get_ylim()
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="k", lw=1.0))
    for (xa, ya), (xb, yb) in (((x1, y1), (0, 1)), ((x1, y0), (0, 0))):
        fig.add_artist(ConnectionPatch((xa, ya), (xb, yb), coordsA="data",
                                       coordsB="axes fraction", axesA=ax, axesB=az,
                                       color="k", lw=0.6, alpha=0.6))
    return fig


def _zoom_box(points: np.ndarray, pad: float, aspect: float = 1.0):
    x0, y0 = points.min(axis=0) - pad
    x1, y1 = points.max(axis=0) + pad
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    w, h = x1 - x0, y1 - y0
    w, h = max(w, h * aspect), max(h, w / aspect)
    return cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2


def fig6(run: Run, out: Path) -> Path:
    """Fig. 6: the path under hard switches with the enlarged chatter area."""
    jumps = run.trace.jumps
    # the obstacle with the most switches, its jump points
    by, key = {}, None
    for jp in jumps:
        if jp.transition.startswith("TT->OA#"):
            key = jp.transition
        if key is not None:
            by.setdefault(key, []).append(jp.after[:2])
    worst = max(by, key=lambda k: len(by[k]))
    pts = np.array(by[worst])
    box = _zoom_box(pts, 0.35, aspect=1.1)
    fig = _path_figure(run, box, "Fig. 6: real robot's path controlled by hard switches "
                       f"(hard_switching.yaml; {len(jumps)} switches)", (-1, 36), (-2.4, 2.8),
                       surface=int(worst.split("#")[1]))
    return _save(fig, out, "fig6_hard_switching_path.png")


def fig8(run: Run, out: Path) -> Path:
    """Fig. 8: the path of the three-mode architecture, enlarged around obstacle 1."""
    o = _obstacles(run)[0]
    pts = np.array([[o["ox"] - o["R"], o["oy"] - o["R"]], [o["xt"], o["oy"] + o["R"]]])
    box = _zoom_box(pts, 0.5, aspect=1.1)
    fig = _path_figure(run, box, "Fig. 8: real robot path with the proposed control "
                       "architecture (three_mode.yaml): obstacle 1 ccw, obstacle 2 cw",
                       (-1, 36), (-2.4, 2.8))
    return _save(fig, out, "fig8_three_mode_path.png")


def fig_circular(run: Run, out: Path) -> Path:
    """The three-mode architecture on the circular reference (beyond the paper)."""
    fig = Figure(figsize=(6.5, 6.5), layout="constrained")
    ax = fig.add_subplot()
    _draw_scene(ax, run, "circle")
    rc = run.param("Rc")
    ax.set_xlim(-rc - 2, rc + 2)
    ax.set_ylim(-rc - 2, rc + 2)
    ax.set_title("three-mode architecture on the circle (circular.yaml)", fontsize=10)
    ax.legend(fontsize=7, loc="center")
    return _save(fig, out, "circular_path.png")


# ------------------------------------------------------------------ Lyapunov plots
def _plot_v(ax, run: Run, mode: str, inactive: bool = True, label: str | None = None):
    first = True
    for t, v, active in lyapunov_segments(run, mode):
        if active:
            ax.plot(t, v, color=MODE_COLORS[mode], lw=1.4, label=label if first else None)
            first = False
        elif inactive:
            ax.plot(t, v, color=MODE_COLORS[mode], lw=0.9, ls="--", alpha=0.7)


def _indicator(ax, run: Run) -> None:
    tr = run.trace
    times = [0.0] + [jp.t for jp in tr.jumps] + [tr.t_final]
    modes = [tr.segments[0].mode] + [jp.target for jp in tr.jumps]
    vals = [INDICATOR[m] for m in modes]
    ax.step(times, vals + [vals[-1]], where="post", color="k", lw=1.1)
    ax.set_yticks(sorted(set(INDICATOR.values())))
    ax.set_ylim(-0.4, 2.4)
    ax.set_ylabel("indicator")
    ax.grid(alpha=0.3, lw=0.5)


def _switch_lines(ax, run: Run) -> None:
    for jp in run.trace.jumps:
        ax.axvline(jp.t, color="0.6", lw=0.6, ls=":")


def fig7(run: Run, out: Path) -> Path:
    """Fig. 7: V_TT and V_OA of the hard-switching run with the switching indicator."""
    fig = Figure(figsize=(11, 6), layout="constrained")
    ax, ai = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1])
    _plot_v(ax, run, "TT", label=r"$V_{TT}$ (dashed: inactive)")
    _plot_v(ax, run, "OA", inactive=False, label=r"$V_{OA}$ (while active)")
    ins = switch_ins(run, "TT")
    ax.plot([t for t, *_ in ins], [v for *_, v in ins], "o", ms=3.5, color="tab:orange",
            label=r"$V_{TT}$ at the switches into TT")
    ax.axhline(ins[0][3], color="tab:orange", lw=0.8, ls="--",
               label=r"$V_{TT}(t_0)$: the MLF bound, exceeded")
    ax.set_ylabel("Lyapunov value")
    ax.set_ylim(bottom=-0.03)
    ax.set_title("Fig. 7: Lyapunov function variations of the two controllers "
                 "(hard switches)", fontsize=11)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3, lw=0.5)
    _indicator(ai, run)
    ai.set_yticks([1, 2])
    ai.set_ylim(0.6, 2.4)
    ai.set_ylabel("indicator\n1 TT, 2 OA")
    ai.set_xlabel("t [s]")
    return _save(fig, out, "fig7_hard_switching_lyapunov.png")


def _fig9_panels(run: Run) -> dict:
    """The five panels of Fig. 9 as drawing functions of an axes."""
    a = run.automaton

    def active(ax):
        for mode in ("TT", "OA", "GG", "GO"):
            if any(s.mode == mode for s in run.trace.segments):
                _plot_v(ax, run, mode, inactive=False, label=f"$V_{{{mode}}}$")
        _switch_lines(ax, run)
        ax.set_ylabel("active V")
        ax.set_title("(a) Lyapunov function of the active controller and switch moments",
                     fontsize=10)
        ax.legend(fontsize=8, ncol=4)

    def vtt(ax):
        _plot_v(ax, run, "TT", label=r"$V_{TT}$ (dashed: inactive)")
        ins = switch_ins(run, "TT")
        for k, (t, _, _, v) in enumerate(ins):
            ax.plot(t, v, "o", color="tab:orange", ms=5)
            ax.annotate(f"$t_{k}$: {v:.3f}", (t, v), textcoords="offset points",
                        xytext=(4, 6), fontsize=8)
        _switch_lines(ax, run)
        ax.set_ylabel(r"$V_{TT}$")
        ax.set_title(r"(b) $V_{TT}$ with the switch moments $t_0, t_1, t_2$ into TT",
                     fontsize=10)
        ax.legend(fontsize=8)

    def ind(ax):
        _indicator(ax, run)
        ax.set_ylabel("indicator")
        ax.set_title("(c) switching indicator: 0 go-to-goal, 1 trajectory tracking, "
                     "2 obstacle avoidance", fontsize=10)

    t, x, modes = path(run)
    _, e, th = geometry.frenet_line(x[:, a.state.index("x")], x[:, a.state.index("y")],
                                    x[:, a.state.index("theta")])

    def err(ax, values, label, title):
        ax.plot(t, values, color="k", lw=1.0)
        _switch_lines(ax, run)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_ylabel(label)
        ax.set_title(title, fontsize=10)

    return {"a": ("fig9a_active_lyapunov.png", active),
            "b": ("fig9b_vtt_switch_moments.png", vtt),
            "c": ("fig9c_switching_indicator.png", ind),
            "d": ("fig9d_lateral_error.png",
                  lambda ax: err(ax, e, "e [m]", "(d) lateral error e")),
            "e": ("fig9e_angular_error.png",
                  lambda ax: err(ax, th, r"$\tilde\theta$ [rad]",
                                 r"(e) angular error $\tilde\theta$"))}


def fig9(run: Run, out: Path) -> list[Path]:
    """Fig. 9(a)-(e), one file per panel and all five in one."""
    panels = _fig9_panels(run)
    paths = []
    for key, (name, draw) in panels.items():
        fig = Figure(figsize=(10, 3.2), layout="constrained")
        ax = fig.add_subplot()
        draw(ax)
        ax.grid(alpha=0.3, lw=0.5)
        ax.set_xlabel("t [s]")
        paths.append(_save(fig, out, name))
    fig = Figure(figsize=(10, 13), layout="constrained")
    axes = fig.subplots(5, 1, sharex=True)
    for ax, (name, draw) in zip(axes, panels.values()):
        draw(ax)
        ax.grid(alpha=0.3, lw=0.5)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 9: Lyapunov functions of the proposed control architecture "
                 "(three_mode.yaml)", fontsize=11)
    paths.append(_save(fig, out, "fig9_three_mode_lyapunov.png"))
    return paths


# ------------------------------------------------------------------ Monte-Carlo
def fig_mc_rates(study, out: Path) -> Path:
    """Chatter and MLF-violation rates with 95 % Clopper-Pearson intervals."""
    metrics = (("chatter", "chatter\n(>= 4 OA switches)"), ("chatter_zeno", "chatter\n(verify.zeno)"),
               ("mlf", "MLF violated\n(relaxed by delta)"),
               ("mlf_strict", "Branicky violated\n(unrelaxed)"))
    fig = Figure(figsize=(9, 4.2), layout="constrained")
    ax = fig.add_subplot()
    width = 0.38
    for j, (name, label, color) in enumerate((("hard_switching", "hard switching (Fig. 3a)",
                                                "tab:red"),
                                               ("three_mode", "three-mode (Fig. 3b)",
                                                "tab:blue"))):
        rates = [study.rates[(name, m)] for m, _ in metrics]
        xs = np.arange(len(metrics)) + (j - 0.5) * width
        p = np.array([r.p for r in rates])
        err = np.array([[r.p - r.lo for r in rates], [r.hi - r.p for r in rates]])
        ax.bar(xs, p, width, color=color, alpha=0.8, label=label)
        ax.errorbar(xs, p, yerr=err, fmt="none", ecolor="k", capsize=4, lw=1)
        for xv, r in zip(xs, rates):
            ax.annotate(f"{r.k}/{r.n}", (xv, r.hi), textcoords="offset points",
                        xytext=(0, 3), ha="center", fontsize=8)
    ax.set_xticks(np.arange(len(metrics)), [lab for _, lab in metrics], fontsize=9)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("fraction of runs")
    ax.set_title(f"Beyond the paper: {study.samples} random obstacle placements and initial "
                 "errors (95 % Clopper-Pearson intervals)", fontsize=10)
    ax.legend(fontsize=9, loc="center right")
    ax.grid(axis="y", alpha=0.3, lw=0.5)
    return _save(fig, out, "mc_rates.png")


def fig_mc_tf(study, out: Path) -> Path:
    """T_f and the full convergence time against the paper's Delta t1 + Delta t2."""
    tf = study.tf
    fig = Figure(figsize=(11, 4.3), layout="constrained")
    ax, ah = fig.subplots(1, 2)
    paper = np.array([p for _, _, p, _ in tf])
    cert = np.array([c for _, _, _, c in tf])
    t_f = np.array([e.t_f for e, _, _, _ in tf])
    conv = np.array([cv.total for _, cv, _, _ in tf])
    ax.plot(paper, t_f, "o", ms=3.5, color="tab:green", label="$T_f$ in the run (GG + GO)")
    ax.plot(paper, conv, "s", ms=3, mfc="none", color="tab:purple",
            label=r"full convergence ($d \leq d_{min}$, then $|\tilde\theta| \leq 1°$)")
    ax.plot(paper, cert, ".", ms=3, color="0.4", label="certified bound")
    lo, hi = 0, max(paper.max(), conv.max()) * 1.05 if len(tf) else 1
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label=r"$= \Delta t_1 + \Delta t_2$")
    ax.plot([lo, hi], [lo, hi / 2], "k:", lw=0.8, label=r"$= (\Delta t_1 + \Delta t_2)/2$")
    ax.set_xlabel(r"paper's $\Delta t_1 + \Delta t_2$ for the entry [s]")
    ax.set_ylabel("time [s]")
    ax.set_title(f"go-to-goal times, {len(tf)} entries (three-mode)", fontsize=10)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, lw=0.5)
    ratio = t_f / paper
    ah.hist(ratio, bins=np.linspace(0, 1.05, 43), color="tab:green", alpha=0.8,
            label="$T_f$ / bound")
    ah.hist(conv / paper, bins=np.linspace(0, 1.05, 43), histtype="step", color="tab:purple",
            lw=1.2, label="full convergence / bound")
    ah.axvline(1.0, color="k", lw=0.8)
    ah.set_xlabel(r"time / ($\Delta t_1 + \Delta t_2$)")
    ah.set_ylabel("GG entries")
    ah.set_title(r"distribution of $T_f$ against the bound", fontsize=10)
    ah.legend(fontsize=8, loc="upper left")
    ah.grid(alpha=0.3, lw=0.5)
    return _save(fig, out, "mc_tf.png")


def make_figures(ctx, out: Path) -> list[Path]:
    """Every figure into directory ``out`` (created); returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [fig6(ctx.hard, out), fig7(ctx.hard, out), fig8(ctx.three_mode, out)]
    files += fig9(ctx.three_mode, out)
    files.append(fig_circular(ctx.circular, out))
    files.append(fig_mc_rates(ctx.montecarlo, out))
    files.append(fig_mc_tf(ctx.montecarlo, out))
    return files
