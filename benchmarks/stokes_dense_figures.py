"""Figures of the dense default scene under flow = "stokes" beside "imposed" at three Pe (issue
11 docs): the fluid's and the droplets' mean u_x(y), and a snapshot with the fluid speed.

    python benchmarks/stokes_dense_figures.py > benchmarks/results/stokes_dense_figures.txt

Same runs as benchmarks/stokes_dense_first_look.py (L = 128, packing 0.67, d = 0.5, default
eta = 680 and flow_every, one seed, t_relax = 5000, t_sim = 20000, the second half analysed), with
a field snapshot at the end. Writes docs/figures/stokes_dense_profiles.png and
docs/figures/stokes_dense_snapshot_Pe{0.8,6.4,25.6}.png, and prints the table of the first look.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
import rustdrops  # noqa: E402
from rustdrops.observables import analyze, empty_channel_profile  # noqa: E402
from rustdrops.plots import droplet_velocity_profile, snapshot  # noqa: E402

FIG = Path(__file__).resolve().parents[1] / "docs" / "figures"
PES = (0.8, 6.4, 25.6)


def main() -> None:
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    print("| Pe | Pe d | flow | flow_every | V_par | Q/Q0 | fluid u(L/2) / (Pe V) |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for ax, pe in zip(axes, PES, strict=True):
            for flow, style in (("imposed", "--"), ("stokes", "-")):
                cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=pe,
                                       t_relax=5000, t_sim=20000, sample_every=100,
                                       flow=flow, overlap_every=0, snapshot_every=20000)
                d = Path(tmp) / f"{flow}-{pe}"
                rustdrops.run(cfg, d)
                r = analyze(d, max_neighbour_frames=50)
                mp = pl.read_parquet(d / "momentum_profile.parquet")
                y, ud = droplet_velocity_profile(mp, cfg)
                scale = pe * cfg.V
                uf = mp["u_fluid"].to_numpy() / scale
                L = cfg.L
                ax.plot(y, ud * cfg.V / scale, style, color="tab:orange",
                        label=f"droplets, {flow}")
                if flow == "stokes":
                    ax.plot(np.r_[0, mp["y"].to_numpy(), L], np.r_[0, uf, 0], "-",
                            color="tab:blue", label="fluid, stokes")
                    snapshot(d, 20000, flow="speed",
                             out=FIG / f"stokes_dense_snapshot_Pe{pe:g}.png")
                else:
                    u0 = empty_channel_profile(cfg) / scale
                    ax.plot(np.r_[0, np.arange(L) + 0.5, L], np.r_[0, u0, 0], ":", color="k",
                            lw=0.8, label="fluid, imposed (Poiseuille)")
                ca = rustdrops.Simulation(cfg).derived()["Ca"]
                fe = cfg.flow_every_ if flow == "stokes" else "-"
                print(f"| {pe:g} | {pe * 0.5:g} | {flow} | {fe} | "
                      f"{r['V_par']:.4g} | {r['Q_rel']:.4f} | {uf[len(uf) // 2]:.4f} |",
                      flush=True)
            ax.set_title(f"Pe = {pe:g} (Pe d = {pe * 0.5:g}, Ca = {ca:.2f})")
            ax.set_xlabel("y [sites]")
            ax.set_xlim(0, 128)
            ax.set_ylim(bottom=0)
        axes[0].set_ylabel(r"$\langle u_x\rangle(y)$ / (Pe V)")
        axes[0].legend(fontsize=7, loc="lower center")
    fig.savefig(FIG / "stokes_dense_profiles.png", dpi=90)


if __name__ == "__main__":
    main()
