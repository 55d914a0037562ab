"""Writes the sweep files of the yielding study (issue 13; plan and measurements in
docs/yielding.md) into studies/yielding/, each with its one command at the top:

    python3 studies/yielding/make_sweeps.py                    # the study (numerics = "fast")
    python3 studies/yielding/make_sweeps.py --numerics paper --dir /tmp/yielding_paper
                                                               # the same with Table S1 numerics

Families (model: dry = flow "imposed", stokes = flow "stokes" at the default eta = 680,
stokes10 = flow "stokes" at eta = 6800; Phi = packing_fraction 0.67, 0.8, 0.9):

* smooth_<model>_phi<Phi>.toml: smooth walls, d = 0.1, 0.5, 2, Pe d = 0.05 ... 12.8 (factor 2)
  and the paper's named points, seeds 0-2 (the engine's random placement);
* rough_<model>_phi<Phi>_s<seed>.toml: the same grid with rough walls (scenes.py: one half-disc
  asperity per wall, frozen droplets 0 and 1), one file per placement (a sweep sets `centers`
  only in [base]); the three seeds of one (model, Phi) share one --out directory
  (runs/rough_<model>_phi<Phi>/s<seed>), so `rustdrops phase-diagram runs/rough_<model>_phi<Phi>`
  bootstraps over them;
* control_smooth_<model>.toml, control_rough_<model>_phi<Phi>_s<seed>.toml: Pe = 0 from the
  same relaxed states (same placement, t_relax and box side L_sub = 32 as every point with
  Pe d <= 3.2, hence the same bytes at the start of the drive) over the longest window, kept in
  their own --out directories (a Pe = 0 point inside a family would enter the phase-diagram
  crossings);
* mirror_rough_stokes_phi<Phi>_s<seed>.toml: the rough placement reflected x -> Lx - x, driven
  forward, at d = 0.5, Pe d <= 0.4 (the reversed drive of the same packing: Pe < 0 is refused by the
  engine); Phi = 0.8, 0.9;
* stage1_*.toml: the d = 0.5 points of rough_stokes_phi0.8/0.9, smooth_stokes_phi0.8/0.9 and
  their controls, with the same --out directories as the full files (docs/yielding.md:
  recommended order);
* stage2_rough_stokes_phi<Phi>_s<seed>.toml: stage 2, d = 0.5, Phi = 0.8, 0.9, relaxed 5e5
  once per placement (`share_relaxation`), its Pe = 0 control a point of the same sweep,
  Pe d = 0.05, 0.2 (4e5) and 0.8, 3.2 (2e5); stage2_smooth_stokes_phi0.9_s<seed>.toml: the
  smooth-walled twins at Phi = 0.9 (the engine's random placement), the same points;
* stage2_rough_stokes_phi1.0/1.05_s<seed>.toml: the same at jamming (nominal Phi = 1.0,
  1.05; no packing_fraction label, which the engine caps at 0.91);
* stage3_rough_stokes_phi<Phi>_s<seed>.toml: stage 2's Pe d = 0.05, 0.2 and control run to
  t_sim = 4e6 from stage 2's relaxed states (stage3.sh copies them; not relaxed again);
* stage3c_rough_stokes_phi0.9_s<1,2>.toml: stage 3's Pe d = 0.2, then its control, on the other
  two placements (the same --out as stage 3);
* stage3d_pinning_phi0.9_s<1,2>.toml: stage 3c's Pe d = 0.2 state kept at t = 3.6e6
  (keep_checkpoints.sh) continued 2e5 under the fast and the paper's numerics ([sweep]
  start_from);
* stage4_rough_stokes_phi0.9_s<seed>.toml: stage 3 again with the engine whose droplet forces
  conserve momentum (docs/yielding.md, section 8.3): relaxed afresh, Pe d = 0.2, control, 0.8;
* stage5_rough_stokes_phi0.9_s<seed>.toml: stage 2's Phi = 0.9 rough-walled points and control
  again with the fixed engine (section 8.4);
* stage6_aged_phi0.9_s0.toml: stage 4's placement-0 control aged to t = 2.4e6 (runs/_kept/),
  driven afresh at Pe d = 0.2, 0.8, 3.2 beside its Pe = 0 continuation (section 8.4);
* stage6b_aged_phi0.9_s0.toml: the same from stage 4's placement-0 Pe d = 0.2 run at t = 2.4e6
  (stopped there), at Pe d = 0.8, 3.2 and Pe = 0;
* stage7_age_phi0.9_s<1,2>.toml, stage7b_age_phi0.9_s<1,2>.toml: the aged protocol (section
  8.5): stage 5's placement-1, -2 controls aged at Pe = 0 to 3.5e6, then to 4.5e6 after placing
  (stage 4's placement-0 control's age);
* stage8_aged_phi0.9_s<seed>.toml: stage 5's points and control from the three aged states;
* stage9_creep_phi0.9_s<seed>_Pe<Pe>.toml: stage 8's points at Pe d <= 0.8 and the control
  continued 4e5 at the same drive from their own final states (the decaying creep);
* stage10_bracket_phi0.9_s<seed>.toml: Pe d = 1.6 and its control for 4e5 from the three aged
  states (between stage 8's linear creep at 0.8 and flow at 3.2);
* stage13_named_phi0.9_s<seed>.toml: the paper's named points at d = 0.5 from the three aged
  L = 128 states (plug flow);
* stage11_age_fss_phi0.9_L<L>_s<seed>.toml, stage12_aged_fss_phi0.9_L<L>_s<seed>.toml: the
  aged protocol at L = 64, 96 (finite size; placements 0-2) and at L = 128 (placements 3, 4):
  each placement relaxed 5e5 and aged at Pe = 0 to 4.5e6 after placing, then Pe d = 0.2, 0.8,
  1.6 (4e5), 3.2 (2e5) and the control from it;
* stage14_age_d<d>_phi0.9_s<seed>.toml, stage15_aged_d<d>_phi0.9_s<seed>.toml: the aged
  protocol at d = 0.1 and 2 (L = 128, placements 0-2), every time (relaxation, age, windows,
  sampling) x d / 0.5: the same M alpha t as d = 0.5's; stage 15 drives each aged state at
  Pe d = 0.2, 0.8, 1.6, 3.2 beside its control (and, at d = 0.1, the paper's Pe = 9.44, 47.1);
* stage14c_age_d0.1_phi0.9_s<seed>.toml, stage15c_aged_d0.1_phi0.9_s<seed>.toml: d = 0.1 aged on
  to 4.5e6 after placing in lattice time, and driven over d = 0.5's windows in lattice time;
* stage16_aged_stokes10_phi0.9_s<seed>.toml: the three aged d = 0.5 states driven with eta =
  6800 (stokes10) at stage 12's drives, beside its control; stage16b_*: the same at Pe d = 0.02,
  0.05, 0.1 (eta = 680's yield stresses), into stage 16's --out; stage16c_*: placement 0 at
  Pe d = 0.02 and its control for 4e6 (eta = 680's 4e5 on the t/eta clock); stage16d_*: the
  same at Pe d = 0.05, 0.1, into stage 16c's --out; stage16e_*: stages 16c, 16d's window on
  placements 1 (Pe d = 0.05, 0.1) and 2 (0.16, 0.32) beside their own control;
* stage22_aged_dry_phi0.9_s<seed>.toml: the dry model (flow = "imposed") from the three aged
  d = 0.5 states at Pe d = 0.05, 0.2, 0.8, 3.2 beside its control;
* stage17_age_phi0.8_s<seed>.toml, stage18_aged_phi0.8_s<seed>.toml: the aged protocol at Phi =
  0.8 (stages 11, 12 at L = 128): relaxed 5e5, aged at Pe = 0 to 4.5e6 after placing, then Pe d
  = 0.2, 0.8, 1.6, 3.2 (and d = 0.5's named points) beside the control; stage18b_*: Pe d =
  6.4, 12.8 from the same states in 48-site boxes;
* stage19_aged_high_phi0.9_s<seed>.toml: Pe d = 6.4, 12.8 from the five aged d = 0.5, Phi = 0.9
  states at L = 128, in 48-site boxes; stage20_aged_high_d<d>_phi0.9_s<seed>.toml: the same
  from the aged d = 0.1 (placement 0) and d = 2 (placements 0, 1) states, 2e5 of lattice time;
* check_paper_rough_stokes_phi0.8_s0.toml: two points of rough_stokes_phi0.8_s0 (d = 0.5,
  Pe d = 0.2, 3.2) with the paper's numerics, to check numerics = "fast" under the drive;
* fss_rough_stokes_phi<Phi>_L<L>_s<seed>.toml (+ control_fss_...): L = 64, 96 (Lx = 128, the
  same asperities per wall length; eta = 680 (L/128)^2, the same Ca), Pe d <= 3.2, Phi = 0.8,
  0.9; L = 128 is the rough_stokes family.

Rough scenes also set packing_fraction = Phi: with explicit centres the engine ignores it (N is
the number of centres), but it labels the runs (observables.parquet's packing_fraction column).
Common: L = 128 (Lx = L), Cahn-Hilliard, t_relax = 5e4 (at Pe = 0; under flow = "stokes" the
fluid is solved during the relaxation from the droplets' forces, G = 0), run length by Pe d
(T_SIM), sample_every = 200, overlap profiles every 1e4, snapshots every 5e4, default flow_every
(13 at eta = 680, 16 at 6800), no [analysis] t_eq (each point's second half).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import scenes
import tomli_w

HERE = Path(__file__).parent
PHIS = (0.67, 0.8, 0.9)
PHIS_DENSE = (1.0, 1.05)  # stage 2 at jamming (rough walls, explicit centres only)
# at 1.05 a squeezed droplet reaches the edge of a 32-site box in the relaxation (seed 0, step
# 679, paper and fast numerics alike); 40 sites relax it (checked to t = 4000)
L_SUB_DENSE = {1.05: 40}
DS = (0.1, 0.5, 2.0)
PED = (0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 6.4, 12.8)
NAMED = {0.5: (0.62, 3.14, 15.7), 0.1: (9.44, 47.1)}  # the paper's named points
SEEDS = (0, 1, 2)
MODELS = {"dry": {"flow": "imposed"}, "stokes": {"flow": "stokes"},
          "stokes10": {"flow": "stokes", "eta": 6800.0}}
T_RELAX = 50000
LAYOUT = ["d", "Pe", "seed", "t_sim"]  # the run directories of a family's sweep
T_CONTROL = 800000
T_RELAX2 = 500000  # stage 2's shared relaxation
T_STAGE2_LONG, T_STAGE2_SHORT = 400000, 200000
T_STAGE3 = 4000000  # stage 3: the small drives to a strain of order 0.1-0.6
T_PIN = 200000  # stage 3d: an arrested state continued under other numerics
T_STAGE3B = 1000000  # stage 3b: Pe d = 0.8 past the strain at which stage 3's 0.2 arrested
T_AGED = 200000  # stage 6: the aged packing's flow curve
T_AGE7 = 2600000  # stage 7: placements 1, 2 aged at Pe = 0 from 9e5 to 3.5e6 after placing
T_AGE7B = 1000000  # stage 7b: and on to 4.5e6, placement 0's age (stage 4's control)
T_CREEP = 400000  # stage 9: stage 8's placement-0 points continued (their creep decays)
T_BRACKET = 400000  # stage 10: Pe d = 1.6 from the three aged states, beside its control
T_NAMED = {0.62: 400000, 3.14: 400000, 15.7: 200000}  # stage 13: the paper's d = 0.5 points
T_AGE11 = 4000000  # stage 11: finite size, after the 5e5 relaxation (4.5e6 after placing)
FSS_L = (64, 96)
# stages 14, 15: the aged protocol at d = 0.1 and 2 on the clock of the interface, M alpha t
# (alpha = eps / d): with eta fixed the model in M alpha t depends on d only through the
# overlap's weight and on the drive only through Pe d (docs/yielding.md, section 8.8), so
# every time is d / 0.5 times the d = 0.5 one
DS_AGED = (0.1, 2.0)
# box sides: at d = 2 a 32-site box let a droplet of placement 0 escape at t = 6964 of the
# relaxation (soft droplets squeezed by the dense placement); 36 and 40 held it to 1.6e4
L_SUB_AGED = {0.1: 32, 2.0: 36}
# stages 14c, 15c: d = 0.1 aged on the lattice clock instead. Its state after stage 14 (9e5 after
# placing) still crept at 0.03-0.12 V at Pe = 0 (section 8.8): the overlap's clock M eps t, which
# is the lattice time at every d, is the slower one at d < 0.5, so stage 14c ages it on to
# 4.5e6 after placing (d = 0.5's age in lattice time) and stage 15c drives it over d = 0.5's
# windows in lattice time (4e5, 2e5 at Pe d >= 3.2), sampled finely enough for both clocks
T_AGE14C = 3600000
# stage 16: the aged d = 0.5 states (at rest: the fluid is still, whatever eta) driven with a
# fluid 10x more viscous (stokes10, eta = 6800: Ca = 1.0 Pe d); eta -> infinity is the dry model
T_STAGE16C = 4000000
# stages 18b, 19: the box side for the strong drives (a droplet stretched along the shear
# reached a 32-site box's edge at Pe d = 7.85, Phi = 0.9, section 8.7); start_from re-embeds
L_SUB_HIGH = 48
SAMPLE_15C = 100
EXTRA_128 = (3, 4)  # stages 11, 12 at L = 128: two more placements (0-2: stages 4-10)


def t_sim(ped: float) -> int:
    """Run length after the relaxation: longer at small Pe d (slow rearrangements)."""
    return 800000 if ped <= 0.1 else 400000 if ped <= 0.4 else 200000


def pe_of(ped: float, d: float) -> float:
    return float(f"{ped / d:.4g}")


def points(ds: tuple[float, ...] = DS, peds: tuple[float, ...] = PED,
           named: bool = True) -> list[dict]:
    """[[points]]: one per (d, run length), Pe listed."""
    out = []
    for d in ds:
        by_len: dict[int, list[float]] = {}
        for ped in peds:
            by_len.setdefault(t_sim(ped), []).append(pe_of(ped, d))
        if named:
            for pe in NAMED.get(d, ()):
                by_len.setdefault(t_sim(pe * d), []).append(pe)
        for ts, pes in sorted(by_len.items()):
            out.append({"d": d, "t_sim": ts, "Pe": sorted(pes)})
    return out


def aged_drives(d: float, k: float) -> list[dict]:
    """[[points]] of stages 15, 15c: the control and Pe d = 0.2, 0.8, 1.6 for T_BRACKET k, 3.2
    for T_STAGE2_SHORT k, and the paper's named points at this d (with 3.2 above Pe d = 3.2)."""
    long = [0.0] + [pe_of(x, d) for x in (0.2, 0.8, 1.6)]
    short = [pe_of(3.2, d)]
    for pe in NAMED.get(d, ()):
        (short if pe * d > 3.2 else long).append(pe)
    return [{"t_sim": round(T_BRACKET * k), "Pe": sorted(long)},
            {"t_sim": round(T_STAGE2_SHORT * k), "Pe": sorted(short)}]


def base(numerics: str, model: str, L: int = 128, **extra) -> dict:
    b = {"L": L, "dynamics": "cahn-hilliard", "numerics": numerics, "t_relax": T_RELAX,
         "sample_every": 200, "overlap_every": 10000, "snapshot_every": 50000,
         **MODELS[model]}
    if L != 128 and b["flow"] == "stokes":  # the same Ca: eta scaled by (L/128)^2
        b["eta"] = b.get("eta", 680.0) * (L / 128) ** 2
    b.update(extra)
    return b


def write(outdir: Path, name: str, out: str, data: dict, note: str) -> None:
    head = (f"# {note}\n# generated by studies/yielding/make_sweeps.py; plan: docs/yielding.md\n"
            f"#   rustdrops sweep studies/yielding/{name}.toml --out studies/yielding/runs/{out} "
            "--workers 2\n")
    (outdir / f"{name}.toml").write_text(head + tomli_w.dumps(data))


def write_shared(outdir: Path, names: list[str], name: str, out: str, b: dict,
                 pts: list[dict], note: str) -> None:
    """A stage file: its points share one relaxation (``[sweep] share_relaxation``) and keep
    their final states (``keep_final_state``: a finished point can be continued, run(start=))."""
    write(outdir, name, out, {"base": b, "points": pts,
                              "sweep": {"layout": LAYOUT, "share_relaxation": True,
                                        "keep_final_state": True}}, note)
    names.append(name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--numerics", default="fast", choices=("fast", "paper"))
    ap.add_argument("--dir", default=str(HERE), help="where to write the files")
    a = ap.parse_args()
    od = Path(a.dir)
    od.mkdir(parents=True, exist_ok=True)
    num = a.numerics
    names = []
    layout = LAYOUT
    for model in MODELS:
        # smooth walls: the engine's random placement from the seed
        for phi in PHIS:
            n = f"smooth_{model}_phi{phi}"
            write(od, n, n, {"base": base(num, model, packing_fraction=phi),
                             "grid": {"seed": list(SEEDS)}, "points": points(),
                             "sweep": {"layout": layout}},
                  f"smooth walls, {model}, Phi = {phi}, seeds 0-2")
            names.append(n)
        n = f"control_smooth_{model}"
        write(od, n, n, {"base": base(num, model, Pe=0.0, t_sim=T_CONTROL),
                         "grid": {"seed": list(SEEDS), "packing_fraction": list(PHIS),
                                  "d": list(DS)},
                         "sweep": {"layout": ["packing_fraction", "d", "seed"]}},
              f"Pe = 0 controls of the smooth_{model}_* families (same relaxed states)")
        names.append(n)
        # rough walls: one file per placement
        for phi in PHIS:
            for s in SEEDS:
                sc = scenes.rough_scene(phi, s)
                b = base(num, model, seed=s, packing_fraction=phi, **sc)
                n, o = f"rough_{model}_phi{phi}_s{s}", f"rough_{model}_phi{phi}/s{s}"
                write(od, n, o, {"base": b, "points": points(), "sweep": {"layout": layout}},
                      f"rough walls, {model}, Phi = {phi}, placement seed {s}")
                names.append(n)
                n, o = (f"control_rough_{model}_phi{phi}_s{s}",
                        f"control_rough_{model}_phi{phi}/s{s}")
                write(od, n, o, {"base": {**b, "Pe": 0.0, "t_sim": T_CONTROL},
                                 "grid": {"d": list(DS)},
                                 "sweep": {"layout": ["d", "Pe", "seed"]}},
                      f"Pe = 0 control of rough_{model}_phi{phi}_s{s}")
                names.append(n)
    # the reversed drive: mirrored placements, small drives
    for phi in (0.8, 0.9):
        for s in SEEDS:
            sc = scenes.rough_scene(phi, s, mirror=True)
            n, o = f"mirror_rough_stokes_phi{phi}_s{s}", f"mirror_rough_stokes_phi{phi}/s{s}"
            write(od, n, o, {"base": base(num, "stokes", seed=s, packing_fraction=phi, **sc),
                             "points": points(ds=(0.5,), peds=(0.05, 0.1, 0.2, 0.4),
                                              named=False),
                             "sweep": {"layout": layout}},
                  f"rough_stokes_phi{phi}_s{s} reflected x -> Lx - x (the reversed drive)")
            names.append(n)
    # stage 1 (docs/yielding.md, recommended order): the main question's points at d = 0.5,
    # written into the full families' --out directories (a later run of the full file skips
    # them: same configs, observables present)
    for phi in (0.8, 0.9):
        for s in SEEDS:
            b = base(num, "stokes", seed=s, packing_fraction=phi,
                     **scenes.rough_scene(phi, s))
            n, o = f"stage1_rough_stokes_phi{phi}_s{s}", f"rough_stokes_phi{phi}/s{s}"
            write(od, n, o, {"base": b, "points": points(ds=(0.5,)),
                             "sweep": {"layout": layout}},
                  f"stage 1: the d = 0.5 points of rough_stokes_phi{phi}_s{s}")
            names.append(n)
            n, o = (f"stage1_control_rough_stokes_phi{phi}_s{s}",
                    f"control_rough_stokes_phi{phi}/s{s}")
            write(od, n, o, {"base": {**b, "Pe": 0.0, "t_sim": T_CONTROL, "d": 0.5},
                             "sweep": {"layout": ["d", "Pe", "seed"]}},
                  f"stage 1: the d = 0.5 point of control_rough_stokes_phi{phi}_s{s}")
            names.append(n)
        n, o = f"stage1_smooth_stokes_phi{phi}", f"smooth_stokes_phi{phi}"
        write(od, n, o, {"base": base(num, "stokes", packing_fraction=phi),
                         "grid": {"seed": list(SEEDS)}, "points": points(ds=(0.5,)),
                         "sweep": {"layout": layout}},
              f"stage 1: the d = 0.5 points of smooth_stokes_phi{phi}")
        names.append(n)
    n, o = "stage1_control_smooth_stokes", "control_smooth_stokes"
    write(od, n, o, {"base": base(num, "stokes", Pe=0.0, t_sim=T_CONTROL, d=0.5),
                     "grid": {"seed": list(SEEDS), "packing_fraction": [0.8, 0.9]},
                     "sweep": {"layout": ["packing_fraction", "d", "seed"]}},
          "stage 1: the d = 0.5, Phi = 0.8, 0.9 points of control_smooth_stokes")
    names.append(n)
    # stage 2 (docs/yielding.md, section 8): the controls' creep lasts ~5e5, so each placement
    # is relaxed T_RELAX2 once (share_relaxation) and its Pe = 0 control runs inside the same
    # sweep (the same relaxed state; analyse.py and the phase diagram leave Pe = 0 out). Pe d
    # <= 3.2 keeps every point at the control's box side (L_sub = 32), hence one relaxation.
    # Stage 3: the small drives of stage 2 run 10x longer (section 8: over 4e5 the drive
    # strains the packing by 1-9 % only, where a solid below its yield stress still loads
    # elastically), from stage 2's relaxed states (stage3.sh copies them into OUT/_relaxed/,
    # where the sweep finds them instead of relaxing again).
    small = [0.0, pe_of(0.05, 0.5), pe_of(0.2, 0.5)]
    stages = {2: [{"t_sim": T_STAGE2_LONG, "Pe": small},
                  {"t_sim": T_STAGE2_SHORT, "Pe": [pe_of(0.8, 0.5), pe_of(3.2, 0.5)]}],
              3: [{"t_sim": T_STAGE3, "Pe": small}]}
    for stage, pts in stages.items():
        for phi in (0.8, 0.9):
            for s in SEEDS:
                b = base(num, "stokes", seed=s, packing_fraction=phi, d=0.5,
                         **scenes.rough_scene(phi, s))
                b["t_relax"] = T_RELAX2
                n = f"stage{stage}_rough_stokes_phi{phi}_s{s}"
                o = f"stage{stage}_rough_stokes_phi{phi}/s{s}"
                what = (f" at d = 0.5 relaxed {T_RELAX2:.0e} (shared), with its Pe = 0 "
                        "control" if stage == 2 else
                        f", d = 0.5, Pe d = 0.05, 0.2 and the control for {T_STAGE3:.0e} from "
                        "stage 2's relaxation")
                write_shared(od, names, n, o, b, pts,
                             f"stage {stage}: rough_stokes_phi{phi}_s{s}{what}")
    # stage 3c: stage 3's Pe d = 0.2 (where placement 0 arrested) and its control on the other
    # placements of Phi = 0.9, the drive first (a stable sort by cost keeps the file's order):
    # the arrest is read from the driven point's own V_par, the control then pairs it and
    # stage 3b's Pe d = 0.8 of the same placement. The same --out as stage 3
    for s in SEEDS[1:]:
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5,
                 **scenes.rough_scene(0.9, s))
        b["t_relax"] = T_RELAX2
        write_shared(od, names, f"stage3c_rough_stokes_phi0.9_s{s}",
                     f"stage3_rough_stokes_phi0.9/s{s}", b,
                     [{"t_sim": T_STAGE3, "Pe": [pe_of(0.2, 0.5), 0.0]}],
                     f"stage 3c: rough_stokes_phi0.9_s{s}, d = 0.5, Pe d = 0.2 then its "
                     f"control for {T_STAGE3:.0e} from stage 2's relaxation")
    # stage 3d: the state kept near the end of each stage-3c Pe d = 0.2 run (keep_checkpoints.sh:
    # its last checkpoint, t = 3.6e6) continued at the same drive for T_PIN under the fast
    # numerics (the twin: clocks restart and the fluid is re-solved, as for the other) and under
    # the paper's (Table S1 dt, 5-point Laplacian): first meant as a grid-pinning check of an
    # arrest; run with the fixed engine of docs/yielding.md section 8.3, it checks the fix on
    # those states
    for s in SEEDS[1:]:
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5, Pe=pe_of(0.2, 0.5),
                 **scenes.rough_scene(0.9, s))
        b.update(t_relax=0, t_sim=T_PIN)
        n = f"stage3d_pinning_phi0.9_s{s}"
        write(od, n, f"stage3d_pinning_phi0.9/s{s}",
              {"base": b, "grid": {"numerics": ["fast", "paper"]},
               "sweep": {"layout": ["numerics"], "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/stage3_phi0.9_s{s}_Pe"
                                       f"{pe_of(0.2, 0.5)}.bin"}},
              f"stage 3d: the Pe d = 0.2 state of rough_stokes_phi0.9_s{s} at t = 3.6e6 continued "
              f"{T_PIN:.0e} under the fast and the paper's numerics")
        names.append(n)
    # stage 4 (docs/yielding.md, section 8.3): the rough-walled runs so far carried a lattice error
    # of the droplets' forces (a spurious net force on the fluid of the order of the small
    # drives), fixed in the engine; stage 3's question again with the fixed engine, in new --out
    # directories (the old runs have the same configs and would be taken as finished): each
    # placement of Phi = 0.9 relaxed T_RELAX2 afresh (shared), then Pe d = 0.2, its control and
    # Pe d = 0.8 to T_STAGE3 (in this order), final states kept
    for s in SEEDS:
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5,
                 **scenes.rough_scene(0.9, s))
        b["t_relax"] = T_RELAX2
        write_shared(od, names, f"stage4_rough_stokes_phi0.9_s{s}",
                     f"stage4_rough_stokes_phi0.9/s{s}", b,
                     [{"t_sim": T_STAGE3, "Pe": [pe_of(0.2, 0.5), 0.0, pe_of(0.8, 0.5)]}],
                     f"stage 4: rough_stokes_phi0.9_s{s} with the fixed engine, d = 0.5 relaxed "
                     f"{T_RELAX2:.0e} (shared), Pe d = 0.2, the control and 0.8 for {T_STAGE3:.0e}")
    # stage 5 (docs/yielding.md, section 8.4): stage 2's Phi = 0.9 rough-walled flow curve again
    # with the fixed engine (stage 2 carried the lattice error), the same points and control, in
    # new --out directories; placement 0's relaxation is stage 4's (the same relaxed state)
    for s in SEEDS:
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5,
                 **scenes.rough_scene(0.9, s))
        b["t_relax"] = T_RELAX2
        write_shared(od, names, f"stage5_rough_stokes_phi0.9_s{s}",
                     f"stage5_rough_stokes_phi0.9/s{s}", b, stages[2],
                     f"stage 5: stage 2's rough_stokes_phi0.9_s{s} with the fixed engine, d = 0.5 "
                     f"relaxed {T_RELAX2:.0e} (shared), with its Pe = 0 control")
    # stage 6 (docs/yielding.md, section 8.4): stage 4's placement-0 control, aged at Pe = 0 to
    # t = 2.4e6 (its droplets' mean shape anisotropy relaxed, its creep stopped; the state kept
    # by hand from its checkpoint into runs/_kept/), driven afresh at Pe d = 0.2, 0.8, 3.2 for
    # T_AGED beside its own Pe = 0 continuation: the flow curve of the aged packing
    b = base(num, "stokes", seed=0, packing_fraction=0.9, d=0.5, **scenes.rough_scene(0.9, 0))
    b["t_relax"] = 0
    write(od, "stage6_aged_phi0.9_s0", "stage6_aged_phi0.9/s0",
          {"base": b, "points": [{"t_sim": T_AGED, "Pe": [0.0] + [pe_of(x, 0.5)
                                                               for x in (0.2, 0.8, 3.2)]}],
           "sweep": {"layout": LAYOUT, "keep_final_state": True,
                     "start_from": "studies/yielding/runs/_kept/stage4_phi0.9_s0_ctrl_aged.bin"}},
          f"stage 6: stage 4's placement-0 control aged to t = 2.4e6, driven at Pe d = 0.2, 0.8, "
          f"3.2 and continued at Pe = 0 for {T_AGED:.0e}")
    names.append("stage6_aged_phi0.9_s0")
    # stage 6b: the same from stage 4's placement-0 Pe d = 0.2 run at t = 2.4e6, aged under the
    # drive and stopped there (own V_par -5e-3, fluid flux 1 % of the empty rough channel's): does
    # a larger drive move it (the yield stress bracket)?
    write(od, "stage6b_aged_phi0.9_s0", "stage6b_aged_phi0.9/s0",
          {"base": b, "points": [{"t_sim": T_AGED, "Pe": [0.0] + [pe_of(x, 0.5)
                                                               for x in (0.8, 3.2)]}],
           "sweep": {"layout": LAYOUT, "keep_final_state": True,
                     "start_from": "studies/yielding/runs/_kept/stage4_phi0.9_s0_Pe0.4_aged.bin"}},
          f"stage 6b: stage 4's placement-0 Pe d = 0.2 run at t = 2.4e6 (stopped), driven at "
          f"Pe d = 0.8, 3.2 and continued at Pe = 0 for {T_AGED:.0e}")
    names.append("stage6b_aged_phi0.9_s0")
    # stage 7 (docs/yielding.md, section 8.5): the aged protocol. Placements 1 and 2 aged at
    # Pe = 0 from stage 5's controls (t = 4e5 after the 5e5 relaxation, their final states copied
    # to runs/_kept/ by stage7.sh) for T_AGE7 (to 3.5e6 after placing), then (stage 7b, from
    # stage 7's final state) T_AGE7B more: 4.5e6 after placing, the age of stage 4's placement-0
    # control (whose anisotropy and creep ended at 2.5-2.8e6 of age)
    for s in SEEDS[1:]:
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5,
                 **scenes.rough_scene(0.9, s))
        b.update(t_relax=0, t_sim=T_AGE7, Pe=0.0)
        n = f"stage7_age_phi0.9_s{s}"
        write(od, n, f"stage7_age_phi0.9/s{s}",
              {"base": b, "sweep": {"layout": LAYOUT, "keep_final_state": True,
                                    "start_from": f"studies/yielding/runs/_kept/stage5_phi0.9_"
                                                  f"s{s}_ctrl_final.bin"}},
              f"stage 7: stage 5's placement-{s} control (t = 4e5 after the 5e5 relaxation) aged "
              f"{T_AGE7:.1e} more at Pe = 0")
        names.append(n)
        b["t_sim"] = T_AGE7B
        n = f"stage7b_age_phi0.9_s{s}"
        write(od, n, f"stage7b_age_phi0.9/s{s}",
              {"base": b, "sweep": {"layout": LAYOUT, "keep_final_state": True,
                                    "start_from": f"studies/yielding/runs/_kept/stage7_phi0.9_"
                                                  f"s{s}_aged.bin"}},
              f"stage 7b: stage 7's placement-{s} state (3.5e6 after placing) aged {T_AGE7B:.1e} "
              f"more at Pe = 0, to 4.5e6")
        names.append(n)
    # stage 8: stage 5's points (Pe d = 0.05, 0.2 for 4e5, 0.8, 3.2 for 2e5, the Pe = 0
    # control) from the three aged states (placement 0: stage 4's control at 4e6 + 1)
    def aged(s: int) -> tuple[dict, str]:
        """The base of a run from placement s's aged state, and that state's --start-from."""
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5,
                 **scenes.rough_scene(0.9, s))
        b["t_relax"] = 0
        start = ("stage4_phi0.9_s0_ctrl_final.bin" if s == 0
                 else f"stage7b_phi0.9_s{s}_aged.bin")
        return b, start

    for s in SEEDS:
        b, start = aged(s)
        n = f"stage8_aged_phi0.9_s{s}"
        write(od, n, f"stage8_aged_phi0.9/s{s}",
              {"base": b, "points": stages[2],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 8: stage 5's flow-curve points and control from placement {s} aged at "
              f"Pe = 0 to 4.5e6 after placing")
        names.append(n)
    # stage 9: stage 8's points, whose drive-driven velocity at Pe d <= 0.8 decays through the
    # whole window (creep of the aged solid, proportional to the drive), continued T_CREEP at
    # the same drive from each point's own final state (stage9.sh copies them into
    # runs/_kept/), with the control likewise: does the creep stop, or settle to a flow?
    for s in SEEDS:
        b, _ = aged(s)
        for ped, ts in ((0.0, T_STAGE2_LONG), (0.05, T_STAGE2_LONG), (0.2, T_STAGE2_LONG),
                        (0.8, T_STAGE2_SHORT)):
            pe = pe_of(ped, 0.5)
            n = f"stage9_creep_phi0.9_s{s}_Pe{pe}"
            write(od, n, f"stage9_creep_phi0.9/s{s}",
                  {"base": {**b, "Pe": pe, "t_sim": T_CREEP},
                   "sweep": {"layout": LAYOUT, "keep_final_state": True,
                             "start_from": f"studies/yielding/runs/_kept/stage8_phi0.9_s{s}_"
                                           f"Pe{pe}_final.bin"}},
                  f"stage 9: stage 8's placement-{s} point at Pe d = {ped} (t_sim = {ts:.0e} "
                  f"from the aged state) continued {T_CREEP:.0e} at the same drive")
            names.append(n)
    # stage 10: stage 8 found the aged packings' mobility the same decaying function of time
    # at Pe d = 0.05, 0.2 and 0.8 (a linear solid's creep) and levelling off at 3.2 (flow):
    # Pe d = 1.6 in between, from the same three aged states for T_BRACKET, beside a Pe = 0
    # control over the same window in the same sweep
    for s in SEEDS:
        b, start = aged(s)
        n = f"stage10_bracket_phi0.9_s{s}"
        write(od, n, f"stage10_bracket_phi0.9/s{s}",
              {"base": b, "points": [{"t_sim": T_BRACKET, "Pe": [0.0, pe_of(1.6, 0.5)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 10: Pe d = 1.6 and its Pe = 0 control for {T_BRACKET:.0e} from placement "
              f"{s} aged at Pe = 0 to 4.5e6 after placing")
        names.append(n)
    # stage 2 at jamming (docs/yielding.md, section 8.2): nominal Phi = 1.0 is effectively 0.83
    # by body area (Phi = 0.8 / 0.9 are 0.71 / 0.78, below random close packing), the first
    # place a jamming yield stress can appear; 1.05 on 40-site boxes only 0.79 (the vapour
    # fills the larger boxes). No packing_fraction label:
    # the engine refuses >= 0.91 even with explicit centres; analyse.py reads Phi from the
    # family name instead.
    for phi in PHIS_DENSE:
        for s in SEEDS:
            b = base(num, "stokes", seed=s, d=0.5, **scenes.rough_scene(phi, s))
            b["t_relax"] = T_RELAX2
            if phi in L_SUB_DENSE:
                b["L_sub"] = L_SUB_DENSE[phi]
            n = f"stage2_rough_stokes_phi{phi}_s{s}"
            write_shared(od, names, n, f"stage2_rough_stokes_phi{phi}/s{s}", b, stages[2],
                         f"stage 2 at jamming: rough_stokes, nominal Phi = {phi}, seed {s}, "
                         f"d = 0.5 relaxed {T_RELAX2:.0e} (shared), with its Pe = 0 control")
    # stage 3b: stage 3 found Pe d = 0.2 arresting after a strain of ~0.15 (section 8.1), a
    # strain the larger drives of stage 2 never reached: Pe d = 0.8 to t_sim = 1e6 (strain ~0.45
    # if it flows on), from the same relaxed state, beside stage 3 in the same family (its
    # Pe = 0 control covers the window; analyse.py and stage3.py pair it from there)
    for phi in (0.8, 0.9):
        for s in SEEDS:
            b = base(num, "stokes", seed=s, packing_fraction=phi, d=0.5,
                     **scenes.rough_scene(phi, s))
            b["t_relax"] = T_RELAX2
            n = f"stage3b_rough_stokes_phi{phi}_s{s}"
            write_shared(od, names, n, f"stage3_rough_stokes_phi{phi}/s{s}_long", b,
                         [{"t_sim": T_STAGE3B, "Pe": [pe_of(0.8, 0.5)]}],
                         f"stage 3b: rough_stokes_phi{phi}_s{s}, d = 0.5, Pe d = 0.8 for "
                         f"{T_STAGE3B:.0e} from stage 2's relaxation (control: stage 3's)")
    # stage 2's smooth-walled twin (the engine's random placement, no asperity): Phi = 0.9,
    # the same drives and control. Seed 1's placement blew up at relaxation step 11 under the
    # fast numerics before the relaxation's warm-up (docs/performance.md section 11), so seed 3
    # stood in for it in stage 2
    for s in (0, 1, 2, 3):
        b = base(num, "stokes", seed=s, packing_fraction=0.9, d=0.5)
        b["t_relax"] = T_RELAX2
        n = f"stage2_smooth_stokes_phi0.9_s{s}"
        write_shared(od, names, n, f"stage2_smooth_stokes_phi0.9/s{s}", b, stages[2],
                     f"stage 2: smooth walls, stokes, Phi = 0.9, seed {s}, d = 0.5 relaxed "
                     f"{T_RELAX2:.0e} (shared), with its Pe = 0 control")
    # the fast numerics checked against the paper's on the main question's scene
    sc = scenes.rough_scene(0.8, 0)
    n, o = "check_paper_rough_stokes_phi0.8_s0", "check_paper_rough_stokes_phi0.8/s0"
    write(od, n, o, {"base": base("paper", "stokes", seed=0, packing_fraction=0.8, **sc),
                     "points": points(ds=(0.5,), peds=(0.2, 3.2), named=False),
                     "sweep": {"layout": layout}},
          "rough_stokes_phi0.8_s0 at d = 0.5, Pe d = 0.2 and 3.2 with the paper's numerics")
    names.append(n)
    # stage 13 (docs/yielding.md, section 8.7): the paper's named points at d = 0.5 (Pe = 0.62,
    # 3.14, 15.7) from the three aged L = 128 states, for the plug-flow profiles (item 3); their
    # Pe = 0 control over the same window from the same state is stage 10's
    for s in SEEDS:
        b, start = aged(s)
        by_len: dict[int, list[float]] = {}
        for pe, ts in T_NAMED.items():
            by_len.setdefault(ts, []).append(pe)
        n = f"stage13_named_phi0.9_s{s}"
        # the aged state's boxes (32 sites; Pe d = 7.85 would take 36, which the state does not
        # fit): at Phi = 0.9 the neighbours bound a droplet's stretch
        write(od, n, f"stage13_named_phi0.9/s{s}",
              {"base": {**b, "L_sub": 32},
               "points": [{"t_sim": ts, "Pe": pes} for ts, pes in by_len.items()],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 13: the paper's d = 0.5 points (Pe = 0.62, 3.14, 15.7) from placement {s} "
              "aged at Pe = 0 to 4.5e6 after placing (control: stage 10's)")
        names.append(n)
    # stages 11 and 12 (docs/yielding.md, section 8.6): the aged protocol at L = 64, 96 (Lx =
    # 128, eta = 680 (L/128)^2: the same sigma_w R / sigma at the same Pe d), Phi = 0.9, d = 0.5,
    # three placements: relaxed T_RELAX2 and aged at Pe = 0 to 4.5e6 after placing (stage 11, the
    # age of the L = 128 states), then from each aged state (stage11.sh keeps it in runs/_kept/)
    # Pe d = 0.2, 0.8, 1.6 and the control for T_BRACKET and 3.2 for T_STAGE2_SHORT (stage 12);
    # the same at L = 128 on placements 3 and 4 (the seed spread of the L = 128 threshold)
    for L, seeds in [(L, SEEDS) for L in FSS_L] + [(128, EXTRA_128)]:
        for s in seeds:
            b = base(num, "stokes", L=L, Lx=128, d=0.5, seed=s, packing_fraction=0.9,
                     **scenes.rough_scene(0.9, s, L=L, lx=128))
            tag = f"phi0.9_L{L}_s{s}"
            n = f"stage11_age_fss_{tag}"
            write(od, n, f"stage11_age_fss_phi0.9/L{L}/s{s}",
                  {"base": {**b, "t_relax": T_RELAX2, "t_sim": T_AGE11, "Pe": 0.0},
                   "sweep": {"layout": ["L", "Pe", "seed", "t_sim"], "keep_final_state": True}},
                  f"stage 11: finite size, L = {L}, placement {s}, relaxed {T_RELAX2:.0e} and "
                  f"aged {T_AGE11:.0e} at Pe = 0 (4.5e6 after placing)")
            names.append(n)
            n = f"stage12_aged_fss_{tag}"
            write(od, n, f"stage12_aged_fss_phi0.9/L{L}/s{s}",
                  {"base": {**b, "t_relax": 0},
                   "points": [{"t_sim": T_BRACKET,
                               "Pe": [0.0] + [pe_of(x, 0.5) for x in (0.2, 0.8, 1.6)]},
                              {"t_sim": T_STAGE2_SHORT, "Pe": [pe_of(3.2, 0.5)]}],
                   "sweep": {"layout": ["L", "Pe", "seed", "t_sim"], "keep_final_state": True,
                             "start_from": f"studies/yielding/runs/_kept/stage11_fss_{tag}_"
                                           "aged.bin"}},
                  f"stage 12: finite size, L = {L}, placement {s}: Pe d = 0.2, 0.8, 1.6, 3.2 "
                  "and the control from stage 11's aged state")
            names.append(n)
    # stages 14 and 15 (docs/yielding.md, section 8.8): sigma_y against d. The d = 0.5 aged
    # protocol (relaxed 5e5, aged at Pe = 0 to 4.5e6 after placing, windows 4e5 and 2e5 at Pe d
    # = 3.2) with every time x d / 0.5, on the L = 128 placements 0-2 (the d = 0.5 thresholds
    # of section 8.6: a paired comparison); one box side per d throughout (start_from keeps it)
    for d in DS_AGED:
        k = d / 0.5
        for s in SEEDS:
            b = base(num, "stokes", d=d, seed=s, packing_fraction=0.9,
                     L_sub=L_SUB_AGED[d], **scenes.rough_scene(0.9, s))
            b.update(sample_every=round(200 * k), overlap_every=round(10000 * k),
                     snapshot_every=round(50000 * k))
            tag = f"d{d}_phi0.9_s{s}"
            n = f"stage14_age_{tag}"
            write(od, n, f"stage14_age_phi0.9/d{d}/s{s}",
                  {"base": {**b, "t_relax": round(T_RELAX2 * k), "t_sim": round(T_AGE11 * k),
                            "Pe": 0.0},
                   "sweep": {"layout": LAYOUT, "keep_final_state": True}},
                  f"stage 14: d = {d}, placement {s}, relaxed {T_RELAX2 * k:.1e} and aged "
                  f"{T_AGE11 * k:.1e} at Pe = 0 (d = 0.5's 5e5 and 4e6 x d / 0.5)")
            names.append(n)
            n = f"stage15_aged_{tag}"
            write(od, n, f"stage15_aged_phi0.9/d{d}/s{s}",
                  {"base": {**b, "t_relax": 0}, "points": aged_drives(d, k),
                   "sweep": {"layout": LAYOUT, "keep_final_state": True,
                             "start_from": f"studies/yielding/runs/_kept/stage14_{tag}_"
                                           "aged.bin"}},
                  f"stage 15: d = {d}, placement {s}: Pe d = 0.2, 0.8, 1.6, 3.2 and the "
                  "control from stage 14's aged state, windows x d / 0.5")
            names.append(n)
        if d >= 0.5:
            continue
        for s in SEEDS:
            b = base(num, "stokes", d=d, seed=s, packing_fraction=0.9,
                     L_sub=L_SUB_AGED[d], **scenes.rough_scene(0.9, s))
            b["t_relax"] = 0
            tag = f"d{d}_phi0.9_s{s}"
            n = f"stage14c_age_{tag}"
            write(od, n, f"stage14c_age_phi0.9/d{d}/s{s}",
                  {"base": {**b, "t_sim": T_AGE14C, "Pe": 0.0},
                   "sweep": {"layout": LAYOUT, "keep_final_state": True,
                             "start_from": f"studies/yielding/runs/_kept/stage14_{tag}_aged.bin"}},
                  f"stage 14c: d = {d}, placement {s}: stage 14's aged state (9e5 after placing) "
                  f"aged {T_AGE14C:.1e} more at Pe = 0, to 4.5e6 in lattice time")
            names.append(n)
            n = f"stage15c_aged_{tag}"
            write(od, n, f"stage15c_aged_phi0.9/d{d}/s{s}",
                  {"base": {**b, "sample_every": SAMPLE_15C}, "points": aged_drives(d, 1.0),
                   "sweep": {"layout": LAYOUT, "keep_final_state": True,
                             "start_from": f"studies/yielding/runs/_kept/stage14c_{tag}_"
                                           "aged.bin"}},
                  f"stage 15c: d = {d}, placement {s}: Pe d = 0.2, 0.8, 1.6, 3.2, the paper's "
                  "named points and the control from stage 14c's aged state, d = 0.5's windows")
            names.append(n)
    # stage 20: Pe d = 6.4, 12.8 from the aged d = 0.1 (stage 14c) and d = 2 (stage 14) states
    # over T_STAGE2_SHORT of lattice time in L_SUB_HIGH-site boxes (control: stage 15c's, 15's)
    for d, s, start in ((0.1, 0, "stage14c_d0.1_phi0.9_s0_aged.bin"),
                        (2.0, 0, "stage14_d2.0_phi0.9_s0_aged.bin"),
                        (2.0, 1, "stage14_d2.0_phi0.9_s1_aged.bin")):
        b = base(num, "stokes", d=d, seed=s, packing_fraction=0.9, L_sub=L_SUB_HIGH,
                 **scenes.rough_scene(0.9, s))
        k = d / 0.5
        if d < 0.5:  # stage 15c's sampling
            b.update(t_relax=0, sample_every=SAMPLE_15C)
        else:  # stage 15's
            b.update(t_relax=0, sample_every=round(200 * k), overlap_every=round(10000 * k),
                     snapshot_every=round(50000 * k))
        n = f"stage20_aged_high_d{d}_phi0.9_s{s}"
        write(od, n, f"stage20_aged_high_phi0.9/d{d}/s{s}",
              {"base": b, "points": [{"t_sim": T_STAGE2_SHORT,
                                      "Pe": [pe_of(x, d) for x in (6.4, 12.8)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 20: d = {d}, placement {s} aged to rest, driven at Pe d = 6.4 and 12.8 for "
              f"{T_STAGE2_SHORT:.0e} in {L_SUB_HIGH}-site boxes (control: stage 15c's or 15's)")
        names.append(n)
    # stage 16 (docs/yielding.md, section 8.9): stage 8-10's drives from the three aged d = 0.5
    # states with eta = 6800 (stokes10), beside its own Pe = 0 control
    for s in SEEDS:
        b, start = aged(s)
        b = {**b, **MODELS["stokes10"], "L_sub": 32}
        n = f"stage16_aged_stokes10_phi0.9_s{s}"
        write(od, n, f"stage16_aged_stokes10_phi0.9/s{s}",
              {"base": b,
               "points": [{"t_sim": T_BRACKET,
                           "Pe": [0.0] + [pe_of(x, 0.5) for x in (0.2, 0.8, 1.6)]},
                          {"t_sim": T_STAGE2_SHORT, "Pe": [pe_of(3.2, 0.5)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 16: placement {s} aged at Pe = 0 to 4.5e6 after placing (eta = 680), driven "
              "with eta = 6800 (stokes10) at Pe d = 0.2, 0.8, 1.6, 3.2 beside its control")
        names.append(n)
        # stage 16b: at eta = 6800 the wall stress is 1.0 Pe d sigma/R, so the drives of stage
        # 16 all lie above eta = 680's yield stress (0.04-0.19 sigma/R); the same stresses as
        # there need Pe d = 0.02-0.1. Same --out: its Pe = 0 control is stage 16's (the same run)
        n = f"stage16b_aged_stokes10_phi0.9_s{s}"
        write(od, n, f"stage16_aged_stokes10_phi0.9/s{s}",
              {"base": b,
               "points": [{"t_sim": T_BRACKET,
                           "Pe": [0.0] + [pe_of(x, 0.5) for x in (0.02, 0.05, 0.1)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 16b: placement {s} aged, driven with eta = 6800 at Pe d = 0.02, 0.05, 0.1 "
              "(sigma_w R / sigma = the same numbers), into stage 16's --out (its control)")
        names.append(n)
    # stage 16c: on the viscous clock stage 16b's 4e5 is eta = 680's 4e4; eta = 680's whole
    # window (4e5, over which Pe d = 0.2 creeps to rest) is 4e6 at eta = 6800: placement 0 at
    # sigma_w = 0.02 sigma/R (Pe d = 0.02) and its control for T_STAGE16C
    b, start = aged(0)
    b = {**b, **MODELS["stokes10"], "L_sub": 32, "sample_every": 1000,
         "overlap_every": 100000, "snapshot_every": 500000}
    n = "stage16c_aged_stokes10_phi0.9_s0"
    write(od, n, "stage16c_aged_stokes10_phi0.9/s0",
          {"base": b, "points": [{"t_sim": T_STAGE16C, "Pe": [0.0, pe_of(0.02, 0.5)]}],
           "sweep": {"layout": LAYOUT, "keep_final_state": True,
                     "start_from": f"studies/yielding/runs/_kept/{start}"}},
          f"stage 16c: placement 0 aged, driven with eta = 6800 at Pe d = 0.02 (sigma_w = 0.02 "
          f"sigma/R) beside its control for {T_STAGE16C:.0e}: eta = 680's 4e5 on the t/eta clock")
    names.append(n)
    # stage 16d: the same at sigma_w = 0.05, 0.1 sigma/R (eta = 680's yield stresses on the
    # three placements lie at 0.04-0.11): does eta = 6800 come to rest there too? Into stage 16c's
    # --out, whose Pe = 0 run is the control over the same window
    n = "stage16d_aged_stokes10_phi0.9_s0"
    write(od, n, "stage16c_aged_stokes10_phi0.9/s0",
          {"base": b, "points": [{"t_sim": T_STAGE16C,
                                  "Pe": [pe_of(x, 0.5) for x in (0.05, 0.1)]}],
           "sweep": {"layout": LAYOUT, "keep_final_state": True,
                     "start_from": f"studies/yielding/runs/_kept/{start}"}},
          f"stage 16d: placement 0 aged, driven with eta = 6800 at Pe d = 0.05, 0.1 for "
          f"{T_STAGE16C:.0e}, into stage 16c's --out (its control)")
    names.append(n)
    # stage 16e: stages 16c and 16d's window on placements 1, 2, at the two stresses that
    # bracket each placement's eta = 680 threshold over 4e5 (placement 1: 0.02 < sigma_y <=
    # 0.08, as placement 0's, so 0.05 and 0.1, which bracket placement 0's at eta = 6800;
    # placement 2: 0.16 < sigma_y <= 0.32), beside their own control: a spread over placements
    # for eta = 6800, as eta = 680's
    for s, sig in ((1, (0.05, 0.1)), (2, (0.16, 0.32))):
        b, start = aged(s)
        b = {**b, **MODELS["stokes10"], "L_sub": 32, "sample_every": 1000,
             "overlap_every": 100000, "snapshot_every": 500000}
        n = f"stage16e_aged_stokes10_phi0.9_s{s}"
        write(od, n, f"stage16e_aged_stokes10_phi0.9/s{s}",
              {"base": b, "points": [{"t_sim": T_STAGE16C,
                                      "Pe": [0.0] + [pe_of(x, 0.5) for x in sig]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 16e: placement {s} aged, driven with eta = 6800 at Pe d = "
              f"{sig[0]:g}, {sig[1]:g} beside its control for {T_STAGE16C:.0e} (stages 16c, "
              "16d on placement 0)")
        names.append(n)
    # stage 22: the dry model (the paper's, flow = "imposed") on the same rough scenes, from the
    # three aged d = 0.5 states of stage 8, at Pe d = 0.05, 0.2, 0.8, 3.2 and Pe = 0 for
    # T_STAGE2_SHORT: section 9.1a's symmetry measured on the scenes of columns (b), (c)
    for s in SEEDS:
        b, start = aged(s)
        n = f"stage22_aged_dry_phi0.9_s{s}"
        write(od, n, f"stage22_aged_dry_phi0.9/s{s}",
              {"base": {**b, **MODELS["dry"]},
               "points": [{"t_sim": T_STAGE2_SHORT,
                           "Pe": [0.0] + [pe_of(x, 0.5) for x in (0.05, 0.2, 0.8, 3.2)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 22: the dry model (flow = imposed) from placement {s}'s aged state at "
              f"Pe d = 0.05, 0.2, 0.8, 3.2 beside its control for {T_STAGE2_SHORT:.0e}")
        names.append(n)
    # stages 17 and 18: the aged protocol at Phi = 0.8 (L = 128, d = 0.5, placements 0-2), as
    # stages 11 and 12: relaxed T_RELAX2 and aged at Pe = 0 to 4.5e6 after placing, then Pe d =
    # 0.2, 0.8, 1.6 and the control for T_BRACKET and 3.2 for T_STAGE2_SHORT from the aged state
    for s in SEEDS:
        b = base(num, "stokes", d=0.5, seed=s, packing_fraction=0.8,
                 **scenes.rough_scene(0.8, s))
        tag = f"phi0.8_s{s}"
        n = f"stage17_age_{tag}"
        write(od, n, f"stage17_age_phi0.8/s{s}",
              {"base": {**b, "t_relax": T_RELAX2, "t_sim": T_AGE11, "Pe": 0.0},
               "sweep": {"layout": LAYOUT, "keep_final_state": True}},
              f"stage 17: Phi = 0.8, placement {s}, relaxed {T_RELAX2:.0e} and aged "
              f"{T_AGE11:.0e} at Pe = 0 (4.5e6 after placing)")
        names.append(n)
        n = f"stage18_aged_{tag}"
        write(od, n, f"stage18_aged_phi0.8/s{s}",
              {"base": {**b, "t_relax": 0}, "points": aged_drives(0.5, 1.0),
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/stage17_{tag}_aged.bin"}},
              f"stage 18: Phi = 0.8, placement {s}: Pe d = 0.2, 0.8, 1.6, 3.2 and the control "
              "from stage 17's aged state")
        names.append(n)
        n = f"stage18b_aged_high_{tag}"
        write(od, n, f"stage18b_aged_high_phi0.8/s{s}",
              {"base": {**b, "t_relax": 0, "L_sub": L_SUB_HIGH},
               "points": [{"t_sim": T_STAGE2_SHORT, "Pe": [pe_of(x, 0.5) for x in (6.4, 12.8)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/stage17_{tag}_aged.bin"}},
              f"stage 18b: Phi = 0.8, placement {s}: Pe d = 6.4 and 12.8 from stage 17's aged "
              f"state in {L_SUB_HIGH}-site boxes (control: stage 18's)")
        names.append(n)
    # stage 19: the strong drives of the range (Pe d = 6.4, 12.8) from the five aged d =
    # 0.5, Phi = 0.9 states at L = 128 (placements 0-2: stage 8's starts; 3, 4: stage 11's) in
    # larger boxes (start_from re-embeds the fields; at Pe d = 7.85 a 32-site box let a droplet
    # escape, section 8.7); their control is stage 10's (placements 0-2) and stage 12's (3, 4)
    for s in SEEDS + EXTRA_128:
        if s in SEEDS:
            b, start = aged(s)
        else:
            b = base(num, "stokes", L=128, Lx=128, d=0.5, seed=s, packing_fraction=0.9,
                     **scenes.rough_scene(0.9, s, L=128, lx=128))
            b["t_relax"] = 0
            start = f"stage11_fss_phi0.9_L128_s{s}_aged.bin"
        n = f"stage19_aged_high_phi0.9_s{s}"
        write(od, n, f"stage19_aged_high_phi0.9/s{s}",
              {"base": {**b, "L_sub": L_SUB_HIGH},
               "points": [{"t_sim": T_STAGE2_SHORT, "Pe": [pe_of(x, 0.5) for x in (6.4, 12.8)]}],
               "sweep": {"layout": LAYOUT, "keep_final_state": True,
                         "start_from": f"studies/yielding/runs/_kept/{start}"}},
              f"stage 19: placement {s} aged at Pe = 0 to 4.5e6 after placing, driven at Pe d = "
              "6.4 and 12.8 in larger boxes (control: stage 10's or 12's)")
        names.append(n)
    # finite size: L = 64, 96 at d = 0.5, Lx = 128
    for phi in (0.8, 0.9):
        for L in (64, 96):
            for s in SEEDS:
                sc = scenes.rough_scene(phi, s, L=L, lx=128)
                b = base(num, "stokes", L=L, Lx=128, d=0.5, seed=s, packing_fraction=phi, **sc)
                n = f"fss_rough_stokes_phi{phi}_L{L}_s{s}"
                o = f"fss_rough_stokes_phi{phi}/L{L}/s{s}"
                pts = [{k: v for k, v in p.items() if k != "d"}
                       for p in points(ds=(0.5,), peds=PED[:7], named=False)]
                write(od, n, o, {"base": b, "points": pts,
                                 "sweep": {"layout": ["L", "Pe", "seed", "t_sim"]}},
                      f"finite size: rough walls, stokes, Phi = {phi}, L = {L}, seed {s}")
                names.append(n)
                n, o = (f"control_fss_rough_stokes_phi{phi}_L{L}_s{s}",
                        f"control_fss_rough_stokes_phi{phi}/L{L}/s{s}")
                write(od, n, o, {"base": {**b, "Pe": 0.0, "t_sim": T_CONTROL},
                                 "sweep": {"layout": ["L", "Pe", "seed"]}},
                      f"Pe = 0 control of fss_rough_stokes_phi{phi}_L{L}_s{s}")
                names.append(n)
    (od / "files.txt").write_text("\n".join(names) + "\n")
    print(f"{len(names)} sweep files in {od} (list: {od / 'files.txt'})")


if __name__ == "__main__":
    main()
