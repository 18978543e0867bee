"""PNG work-precision diagrams of the work-precision table
(:mod:`stokes_cradle.runners.bench.work_precision`), in the manner of the SciML
work-precision sets (DiffEqDevTools ``WorkPrecisionSet``): error against cost, log-log,
one line per engine, loop and ladder of settings, the default setting of each line ringed
in black, a point whose outcome word is wrong crossed in red, and each line's observed
order in its legend.  matplotlib's Agg canvas, no pyplot (the conventions of
:mod:`stokes_cradle.runners.sweep.plots`; the ``plots`` extra, ``pip install matplotlib``).

- :func:`plot_case`: one figure per case, one panel per error kind (velocities as a
  fraction of v_imp; the restitution coefficient; theta_R in deg for oblique pairs);
- :func:`plot_accuracy`: the accuracy record's estimate of each verified run against its
  true error (one panel per kind, the line y = x: points below it are honest);
- :func:`plot_defaults`: every engine at its default settings across the cases.
"""
from __future__ import annotations

import math
from pathlib import Path

from stokes_cradle.runners.sweep.figure_style import DEFAULT_DPI, OKABE_ITO, symbol
from stokes_cradle.runners.sweep.plots import import_matplotlib

ERROR_FLOOR = 1e-13
#: Okabe-Ito (colour-blind safe): the engines' colours where a figure separates engines
ENGINE_COLORS = {"mujoco": "#0072B2", "pybullet": "#E69F00", "mujoco-native": "#56B4E9",
                 "pybullet-native": "#F0E442", "theory": "#009E73"}
LOOP_COLORS = {("mujoco", "python"): "#CC79A7", ("pybullet", "python"): "#D55E00"}
MARKERS = {"uniform": "o", "gap_fraction": "s", "rotation_step": "^", "contact_steps": "v",
           "event_tolerance": "D", "dt_free": "P", "fixed": "X", "native_dt": "h", "ivp_rtol": "<",
           "batch_eta": ">", "chain_rtol": "<", "ode_rtol": "<", "verified": "*", "model": "d",
           "closed_form": "|"}
STYLES = {"uniform": "-", "fixed": ":", "native_dt": "-.", "verified": "-", "batch_eta": "--"}
#: engines (and loops) by line style, ladders by colour and marker: every line of a figure
#: differs from the others in a way that survives colour-blindness and grey print
ENGINE_STYLES = {("mujoco", "compiled"): "-", ("mujoco", "python"): (0, (5, 1.5)), ("mujoco", "-"): "-",
                 ("pybullet", "compiled"): "--", ("pybullet", "python"): (0, (1.5, 1.5)), ("pybullet", "-"): "--",
                 ("mujoco-native", "-"): "-.", ("pybullet-native", "-"): (0, (3, 1, 1, 1, 1, 1)),
                 ("theory", "-"): ":"}
WRONG_COLOR = "#D55E00"
KIND_LABELS = {"velocity": r"velocity error $|v - v_\mathrm{ref}| / v_\mathrm{imp}$ (-)",
               "e": r"restitution error $|e - e_\mathrm{ref}|$ (-)",
               "theta_R": r"$\theta_R$ error $|\theta_R - \theta_{R,\mathrm{ref}}|$ (deg)"}
#: the panels' titles (mathtext)
KIND_TITLES = {"velocity": "velocities", "theta_R": r"rotation $\theta_R$"}
KIND_COLUMNS = {"velocity": "err_velocity", "e": "err_e", "theta_R": "err_theta_R"}
EST_COLUMNS = {"velocity": "est_velocity", "e": "est_e", "theta_R": "est_theta_R"}


def _color(engine: str, kernel: str, loops: int) -> str:
    if loops > 1 and (engine, kernel) in LOOP_COLORS:
        return LOOP_COLORS[(engine, kernel)]
    return ENGINE_COLORS.get(engine, "#333333")


def _order_text(orders, case, engine, kernel, ladder, kinds) -> str:
    """', p=1.98/2.01' (the line's observed order per kind; '-' where not measured)."""
    if orders is None or not len(orders):
        return ""
    m = orders[(orders["case"] == case) & (orders["engine"] == engine) & (orders["kernel"] == kernel)
               & (orders["ladder"] == ladder)]
    got = []
    for kind in kinds:
        k = m[m["kind"] == kind]
        got.append(f"{float(k['order'].iloc[0]):.2f}" if len(k) and math.isfinite(float(k["order"].iloc[0])) else "-")
    return "" if all(g == "-" for g in got) else f", p={'/'.join(got)}"


def _y(values):
    return [max(float(v), ERROR_FLOOR) if v is not None and math.isfinite(float(v)) else math.nan for v in values]


def plot_case(df, orders, path: Path, *, load=None, repeats=None) -> Path:
    """The work-precision figure of one case (``df``: that case's rows)."""
    Figure, Canvas = import_matplotlib()
    case = str(df["case"].iloc[0])
    kinds = [k for k in KIND_COLUMNS if KIND_COLUMNS[k] in df and df[KIND_COLUMNS[k]].notna().any()]
    loops = df.loc[df["engine"] == "mujoco", "kernel"].nunique() if (df["engine"] == "mujoco").any() else 1
    fig = Figure(figsize=(6.0 * len(kinds), 6.4))
    Canvas(fig)
    axes = [fig.add_subplot(1, len(kinds), i + 1) for i in range(len(kinds))]
    ok = df[df["status"] == "ok"]
    handles, labels = [], []
    ladders = list(dict.fromkeys(ok["ladder"]))
    ladder_color = {name: OKABE_ITO[i % 7] for i, name in enumerate(ladders)}
    for ax, kind in zip(axes, kinds):
        col = KIND_COLUMNS[kind]
        for (engine, kernel, ladder), g in ok.groupby(["engine", "kernel", "ladder"], sort=False):
            g = g.sort_values("step", ascending=False)  # the ladder's order, coarse to fine
            x, y = list(g["cpu_s"].astype(float)), _y(g[col])
            if all(math.isnan(v) for v in y):
                continue
            color = ladder_color.get(ladder, _color(engine, kernel, loops))
            line = ENGINE_STYLES.get((engine, kernel), STYLES.get(ladder, "--"))
            label = f"{engine}{'' if kernel == '-' else ' [' + kernel + ']'}: " \
                    f"{g['ladder_label'].iloc[0]}{_order_text(orders, case, engine, kernel, ladder, kinds)}"
            if ladder == "closed_form":
                h = ax.axvline(x[0], color=color, ls=":", lw=1.2)
                label = f"theory: closed form (exact), {x[0] * 1e3:.2g} ms"
            else:
                (h,) = ax.plot(x, y, color=color, ls=line, marker=MARKERS.get(ladder, "o"),
                               ms=9 if ladder == "verified" else 5, lw=2.2 if ladder == "verified" else 1.2)
                dflt = g[g["is_default"] == True]  # noqa: E712
                if len(dflt):
                    ax.plot(dflt["cpu_s"].astype(float), _y(dflt[col]), ls="none", marker="o", ms=13, mfc="none",
                            mec="k", mew=1.6)
                wrong = g[g["outcome_ok"] == False]  # noqa: E712
                if len(wrong):
                    ax.plot(wrong["cpu_s"].astype(float), _y(wrong[col]), ls="none", marker="x", ms=10,
                            color=WRONG_COLOR, mew=2.0)
            if kind == kinds[0]:
                handles.append(h)
                labels.append(label)
        unc = df.loc[df["group"] != "theory", f"ref_unc_{kind}"].dropna()
        if len(unc) and float(unc.iloc[0]) > 0:
            ax.axhline(3.0 * float(unc.iloc[0]), color="#777777", ls="--", lw=0.8)
            ax.text(0.01, 3.0 * float(unc.iloc[0]), "3 x reference uncertainty", fontsize=7, va="bottom",
                    color="#555555", transform=ax.get_yaxis_transform())
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"CPU time per run (s, min of {repeats or '?'} runs)")
        ax.set_ylabel(KIND_LABELS[kind] if kind != "e" else _e_label(_e_key(df)))
        ax.grid(True, which="both", alpha=0.25)
        ax.set_title(KIND_TITLES.get(kind, kind) if kind != "e" else f"restitution {symbol(_e_key(df))}")
    (m,) = axes[0].plot([], [], ls="none", marker="o", ms=13, mfc="none", mec="k", mew=1.6)
    (w,) = axes[0].plot([], [], ls="none", marker="x", ms=10, color=WRONG_COLOR, mew=2.0)
    handles += [m, w]
    labels += ["default setting of the line", "outcome word wrong"]
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7.5, frameon=False,
               title=f"p = observed order per panel ({'/'.join(kinds)}): slope of log error vs log step parameter",
               title_fontsize=7.5)
    ref = str(df.loc[df["group"] != "theory", "reference"].iloc[0]) if (df["group"] != "theory").any() else ""
    load_txt = f"; load average {load[0]:.1f}-{load[1]:.1f} (2 cores)" if load else ""
    fig.suptitle(f"{df['title'].iloc[0]}\nreference: {ref}{load_txt}", fontsize=10)
    rows = math.ceil(len(labels) / 3)
    fig.subplots_adjust(bottom=min(0.55, 0.1 + 0.028 * rows), top=0.88, wspace=0.28)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DEFAULT_DPI)
    return path


def _e_key(df) -> str:
    return str(df["e_key"].iloc[0]) if "e_key" in df and df["e_key"].notna().any() else "e"


def _e_label(key: str) -> str:
    """The restitution panel's y label in mathtext: ``e_w`` -> ``$|e_{w} - e_{w}^{ref}|$ (-)``."""
    sym = symbol(key).strip("$")
    return rf"$|{sym} - {sym}^{{\mathrm{{ref}}}}|$ (-)"


def plot_accuracy(df, path: Path) -> Path | None:
    """The accuracy record's estimates against the true errors (None if no run has one)."""
    have = [k for k, c in EST_COLUMNS.items() if c in df and df[c].notna().any()]
    if not have:
        return None
    Figure, Canvas = import_matplotlib()
    fig = Figure(figsize=(5.2 * len(have), 5.4))
    Canvas(fig)
    cases = list(dict.fromkeys(df["case"]))
    cmap = list(OKABE_ITO[:7]) + ["#888888", "#444444"]
    for i, kind in enumerate(have):
        ax = fig.add_subplot(1, len(have), i + 1)
        est, true = EST_COLUMNS[kind], KIND_COLUMNS[kind]
        d = df[df[est].notna() & df[true].notna() & (df["status"] == "ok")]
        lo, hi = math.inf, 0.0
        for j, case in enumerate(cases):
            g = d[d["case"] == case]
            for engine, mk in (("mujoco", "o"), ("pybullet", "s")):
                gg = g[g["engine"] == engine]
                if not len(gg):
                    continue
                x, y = _y(gg[true]), _y(gg[est])
                ax.plot(x, y, ls="none", marker=mk, color=cmap[j % len(cmap)], ms=6 if mk == "o" else 9,
                        mfc="none" if mk == "s" else None)
                for xi, yi, t in zip(x, y, gg["value"]):
                    ax.annotate(f"{float(t):g}", (xi, yi), fontsize=6, xytext=(3, 2), textcoords="offset points",
                                color="#555555")
                lo, hi = min(lo, *x, *y), max(hi, *x, *y)
        if hi > 0:
            lo, hi = max(lo, ERROR_FLOOR) / 2.0, hi * 2.0
            ax.plot([lo, hi], [lo, hi], color="k", lw=0.8)
            ax.fill_between([lo, hi], [lo, hi], [hi, hi], color="#2ca02c", alpha=0.06)
            ax.set_xlim(lo, hi)
            ax.set_ylim(lo, hi)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"true error ({KIND_LABELS[kind]})")
        ax.set_ylabel("estimated error (RunResult.accuracy)")
        ax.set_title(f"{kind}: above y = x the estimate bounds the error")
        ax.grid(True, which="both", alpha=0.25)
        if i == 0:
            for j, case in enumerate(cases):
                if (d["case"] == case).any():
                    ax.plot([], [], ls="none", marker="o", color=cmap[j % len(cmap)], label=case)
            ax.plot([], [], ls="none", marker="o", color="#555", label="mujoco")
            ax.plot([], [], ls="none", marker="s", mfc="none", ms=9, color="#555", label="pybullet")
            ax.legend(fontsize=7)
    fig.suptitle("verified runs (default settings, each point labelled with its --tol): the accuracy record's "
                 "estimate against the true error", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DEFAULT_DPI)
    return path


def plot_defaults(df, path: Path) -> Path | None:
    """Every engine at its default settings, per case: velocity error against cost."""
    d = df[(df["status"] == "ok") & (df["is_default"] == True) & df["ladder"].isin(  # noqa: E712
        ["uniform", "native_dt", "ivp_rtol", "chain_rtol", "model", "verified"])]
    if not len(d):
        return None
    Figure, Canvas = import_matplotlib()
    fig = Figure(figsize=(9.5, 6.5))
    Canvas(fig)
    ax = fig.add_subplot(1, 1, 1)
    cases = list(dict.fromkeys(df["case"]))
    marks = ["o", "s", "^", "v", "D", "P", "X", "h", "*"]
    for (engine, ladder), g in d.groupby(["engine", "ladder"], sort=False):
        for _, r in g.iterrows():
            k = cases.index(r["case"])
            ax.plot([r["cpu_s"]], _y([r["err_velocity"]]), ls="none", marker=marks[k % len(marks)], ms=8,
                    color=ENGINE_COLORS.get(engine, "#333"), mfc="none" if ladder == "verified" else None)
            if not r["outcome_ok"]:
                ax.plot([r["cpu_s"]], _y([r["err_velocity"]]), ls="none", marker="x", ms=10, color=WRONG_COLOR, mew=2)
    for engine, c in ENGINE_COLORS.items():
        if (d["engine"] == engine).any():
            ax.plot([], [], ls="none", marker="o", color=c, label=engine)
    for k, case in enumerate(cases):
        ax.plot([], [], ls="none", marker=marks[k % len(marks)], color="#555", label=case)
    ax.plot([], [], ls="none", marker="o", mfc="none", color="#555", label="verified run (--tol 0.01)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU time per run (s)")
    ax.set_ylabel(KIND_LABELS["velocity"])
    ax.grid(True, which="both", alpha=0.25)
    ax.plot([], [], ls="none", marker="x", ms=10, color=WRONG_COLOR, mew=2, label="outcome word wrong")
    ax.legend(fontsize=7.5, ncol=2)
    ax.set_title("each engine at its default settings (the theory: cradle run's own tolerance)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DEFAULT_DPI)
    return path
