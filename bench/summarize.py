#!/usr/bin/env python3
"""The summary table of one bench/run.sh mode: summarize.py bench/results/<mode>."""
import csv
import datetime
import json
import os
import platform
import subprocess
import sys


def error_table(e):
    out = []
    out.append(f"\n## Error against run time: {e['scene']}, seeds {e['seeds']}, {e['threads']} threads\n")
    n = e["noise_floor"]
    pooled = e.get("noise_floor_pooled")
    out.append("Bias: the mean over seeds of (variant - reference) for the same seed, +- its standard error;")
    out.append("the noise floor is the seed-to-seed std of the references. The criterion is |bias| below the")
    out.append("floor for all four quantities (worst |bias| / floor < 1). The per-seed error mean|variant -")
    out.append("reference| also holds the realization noise (a chaotic run changed at all is a new")
    out.append("realization): about 2/sqrt(pi) = 1.13 x the floor for an exact method.\n")
    out.append("| variant | runs | run time [s] | bias Phi mean | bias Phi std | bias z mean [um] | bias z std [um] | worst abs(bias) / floor | worst per-seed err / floor | lost |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")

    def b(v, k, scale=1.0, digits=4):
        se = v.get(f"bias_{k}_se", float("nan"))
        return f"{v[f'bias_{k}']*scale:+.{digits}f} +- {se*scale:.{digits}f}"

    for v in e["variants"]:
        if not v.get("completed"):
            out.append(f"| {v['variant']} | 0 ({v.get('failed', '?')} failed) | failed | | | | | | | |")
            continue
        runs = f"{v['completed']}" + (f" ({v['failed']} failed)" if v.get("failed") else "")
        worst = v["worst_bias_over_floor"]
        out.append(f"| {v['variant']} | {runs} | {v['wall_time']:.1f} | {b(v, 'phi_mean')} | {b(v, 'phi_std')} | "
                   f"{b(v, 'z_mean', 1e6, 2)} | {b(v, 'z_std', 1e6, 2)} | {worst:.2f} ({v.get('worst_bias_quantity', '?')}) | "
                   f"{v['worst_error_over_noise']:.2f} | {v.get('lost', '')} |")
    out.append(f"| noise floor (seed-to-seed std of the references) | | | {n['phi_mean']:.4f} | {n['phi_std']:.4f} | "
               f"{n['z_mean']*1e6:.2f} | {n['z_std']*1e6:.2f} | 1 | 1.13 | |")
    if pooled:
        out.append(f"| pooled floor (every variant about its own mean) | | | {pooled['phi_mean']:.4f} | {pooled['phi_std']:.4f} | "
                   f"{pooled['z_mean']*1e6:.2f} | {pooled['z_std']*1e6:.2f} | | | |")
    out.append("\nPlot: error/error-pareto.png (worst |bias| / floor against run time).")
    return "\n".join(out)


def stress_table(st):
    out = []
    out.append(f"\n## Stability under stress ({st['scene']} scene)\n")
    out.append("| case | outcome | Phi_t | t/t0 | lost | peak overlap | message / warnings |")
    out.append("|---|---|---|---|---|---|---|")
    for r in st["cases"]:
        if r["exit"] == 0:
            out.append(f"| {r['case']} | {r['outcome']} | {r['phi']:.3f} | {r['t_over_t0']:.2f} | {r['lost']} | {r['peak_overlap']:.2f} | {'; '.join(r['warnings'])[:100]} |")
        else:
            out.append(f"| {r['case']} | {r['outcome']} | | | | | {r['message'][:200]} |")
    return "\n".join(out)


def main():
    d = sys.argv[1]

    def load(name):
        p = os.path.join(d, name)
        return json.load(open(p)) if os.path.exists(p) else None

    cpu = subprocess.run(["sh", "-c", "lscpu | sed -n 's/^Model name: *//p'"], capture_output=True, text=True).stdout.strip()
    print(f"# bench/run.sh {os.path.basename(d)}: {datetime.date.today()}, {cpu}, {os.cpu_count()} cores, {platform.platform()}\n")
    s = load("throughput-settle.json")
    if s:
        print("## Settling throughput (nothing skipped; ns per particle-step)\n")
        print("| particles | gamma [J/m^2] | threads | steps | ns/particle-step | particle-steps/s |")
        print("|---|---|---|---|---|---|")
        for r in s:
            print(f"| {r['particles']} | {r['surface_energy']:g} | {r['threads']} | {r['steps']} | {r['ns_per_particle_step']:.0f} | {r['particle_steps_per_second']:.3g} |")
    o = load("throughput-options.json")
    if o:
        print("\n## Skipping: a settled adhesive bed (after 15,000 steps), 2 threads, best of 3 x 1,000 steps\n")
        print("| re-sort | sleep | asleep | ns/particle-step |")
        print("|---|---|---|---|")
        for r in o:
            print(f"| {r['sort']} | {r['sleep']} | {r['asleep']} of {r['particles']} | {r['ns_per_particle_step']:.0f} |")
    p = os.path.join(d, "throughput-spread.csv")
    if os.path.exists(p):
        print("\n## Whole recoating process (settle, dose, spread, settle)\n")
        print("| scene | threads | sleep | particles | steps | wall time [s] | ns/particle-step | Phi_t | t/t0 |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in csv.DictReader(open(p)):
            print(f"| {os.path.basename(r['scene'])} | {r['threads']} | {r['sleep']} | {r['particles']} | {r['steps']} | {r['wall_time_s']} | {r['ns_per_particle_step']} | {r['phi_mean']} | {r['t_over_t0']} |")
    l = load("lammps.json")
    if l:
        print(f"\n## recoat against LAMMPS: {l['scene']}, skin {l['skin']:g} m\n")
        print("| code | threads / ranks | wall time [s] | ns/particle-step | bed height [um] | bed packing fraction |")
        print("|---|---|---|---|---|---|")
        for r in l["recoat"]:
            print(f"| recoat | {r['threads']} | {r['wall_time']:.1f} | {r['ns_per_particle_step']:.0f} | {r['bed_height']*1e6:.2f} | {r['bed_packing_fraction']:.4f} |")
        for r in l["lammps"]:
            print(f"| LAMMPS | {r['ranks']} | {r['wall_time']:.1f} | {r['ns_per_particle_step']:.0f} | {r['bed_height']*1e6:.2f} | {r['bed_packing_fraction']:.4f} |")
        print(f"\nLAMMPS wall time / recoat wall time: {l['speedup_1']:.2f} (1), {l['speedup_2']:.2f} (2). "
              f"Bed height differs by {100*l['bed_height_rel_diff']:.2f} %, packing fraction by {l['packing_fraction_diff']:+.4f}.")
        sp = l.get("spread")
        if sp:
            print(f"\n## recoat against LAMMPS: {sp['scene']} (blade as a moving block region)\n")
            print("| code | threads / ranks | wall time [s] | ns/particle-step | layer left behind [um] | particles in the strip |")
            print("|---|---|---|---|---|---|")
            for code, key in (("recoat", "threads"), ("LAMMPS", "ranks")):
                for r in sp["recoat" if code == "recoat" else "lammps"]:
                    print(f"| {code} | {r[key]} | {r['wall_time']:.1f} | {r['ns_per_particle_step']:.0f} | "
                          f"{r['layer_thickness']*1e6:.2f} | {r['layer_particles']} |")
            print(f"\nLAMMPS wall time / recoat wall time: {sp['speedup_1']:.2f} (1), {sp['speedup_2']:.2f} (2). "
                  f"The layer the blade leaves behind (particle volume per unit area, x = {sp['strip'][0]*1e3:.3f}.."
                  f"{sp['strip'][1]*1e3:.3f} mm) differs by "
                  + (f"{100*sp['layer_thickness_rel_diff']:.1f} %." if sp['layer_thickness_rel_diff'] is not None else "(no strip: too little travel)."))
        for part, runs in (("settle", l["recoat"] + l["lammps"]), ("spread", (sp or {}).get("recoat", []) + (sp or {}).get("lammps", []))):
            if runs and "wall_times" in runs[0] and len(runs[0]["wall_times"]) > 1:
                print(f"\n{part}: fastest of {len(runs[0]['wall_times'])} round-robin runs each; all wall times [s]: "
                      + "; ".join(f"{r.get('code', 'recoat')} {r.get('threads', r.get('ranks'))}: "
                                  + ", ".join(f"{w:.1f}" for w in r["wall_times"]) for r in runs))
    e = load("error/error-summary.json")
    if e:
        print("\n" + error_table(e))
    st = load("stress/stress.json")
    if st:
        print("\n" + stress_table(st))


if __name__ == "__main__":
    main()
