#!/usr/bin/env python3
"""recoat against LAMMPS (Debian's lammps package) on the identical settling scene.

usage: lammps_compare.py SETTLE_BENCH OUT.json [--particles N] [--steps S]
The same particle set (settle_bench --write-lammps), hooke + linear_history with damping tsuji
0.304421 (e = 0.4), no tension cut-off and the Cundall-Strack slip rule on our side (what LAMMPS'
models do), the same time step and skin. recoat with 1 and 2 OpenMP threads, LAMMPS with 1 and 2
MPI ranks (Debian's build has no OpenMP package). Reports ns per particle-step, the ratio of wall
times and both codes' settled bed height and packing fraction.
"""
import argparse
import json
import math
import os
import re
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def bed(xyzr, side):
    vol = sum(4 / 3 * math.pi * r ** 3 for _, _, _, r in xyzr)
    vz = sum(4 / 3 * math.pi * r ** 3 * z for _, _, z, r in xyzr)
    h = 2 * vz / vol
    return {"bed_height": h, "bed_packing_fraction": vol / (side * side * h)}


def lammps_dump(path):
    lines = open(path).read().splitlines()
    side = float(lines[5].split()[1]) - float(lines[5].split()[0])
    rows = [tuple(map(float, l.split()[1:5])) for l in lines[9:]]
    return rows, side


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    ap.add_argument("out")
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--skin", type=float, default=5e-6)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="recoat-lammps-")
    data = os.path.join(tmp, "bed.data")
    env = dict(os.environ, OMP_WAIT_POLICY="ACTIVE")
    ours = []
    for t in (1, 2):
        final = os.path.join(tmp, f"ours-{t}.csv")
        r = subprocess.run([a.bench, "--particles", str(a.particles), "--threads", str(t), "--gamma", "0",
                            "--steps", str(a.steps), "--skin", str(a.skin), "--cutoff", "0", "--slip", "cs",
                            "--write-lammps", data, "--write-final", final],
                           capture_output=True, text=True, check=True, env=env)
        run = json.loads(r.stdout)[0]
        ours.append(run)
    dt = ours[0]["time_step"]
    theirs = []
    for ranks in (1, 2):
        dump = os.path.join(tmp, f"lammps-{ranks}.dump")
        cmd = ["lmp", "-in", os.path.join(HERE, "lammps", "settle.in"), "-var", "DATA", data, "-var", "DT", repr(dt),
               "-var", "SKIN", repr(a.skin), "-var", "STEPS", str(a.steps), "-var", "OUT", dump,
               "-log", os.path.join(tmp, f"lammps-{ranks}.log"), "-screen", "none"]
        if ranks > 1:
            cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + cmd
        subprocess.run(cmd, check=True, capture_output=True)
        log = open(os.path.join(tmp, f"lammps-{ranks}.log")).read()
        loop = float(re.search(r"Loop time of ([0-9.eE+-]+) on", log).group(1))
        rows, side = lammps_dump(dump)
        t = {"code": "lammps", "ranks": ranks, "particles": len(rows), "steps": a.steps, "time_step": dt,
             "wall_time": loop, "ns_per_particle_step": 1e9 * loop / (a.steps * a.particles)}
        t.update(bed(rows, side))
        theirs.append(t)
    result = {"scene": f"settle {a.particles} particles, {a.steps} steps, gamma 0", "skin": a.skin,
              "recoat": ours, "lammps": theirs,
              "speedup_1": theirs[0]["wall_time"] / ours[0]["wall_time"],
              "speedup_2": theirs[1]["wall_time"] / ours[1]["wall_time"],
              "bed_height_rel_diff": ours[1]["bed_height"] / theirs[1]["bed_height"] - 1,
              "packing_fraction_diff": ours[1]["bed_packing_fraction"] - theirs[1]["bed_packing_fraction"]}
    json.dump(result, open(a.out, "w"), indent=2)
    print(f"settle {a.particles} x {a.steps}: recoat {ours[0]['ns_per_particle_step']:.0f} / {ours[1]['ns_per_particle_step']:.0f} ns, "
          f"LAMMPS {theirs[0]['ns_per_particle_step']:.0f} / {theirs[1]['ns_per_particle_step']:.0f} ns per particle-step (1 / 2); "
          f"speed-up {result['speedup_1']:.2f} / {result['speedup_2']:.2f}; bed height {ours[1]['bed_height']*1e6:.1f} vs "
          f"{theirs[1]['bed_height']*1e6:.1f} um, packing {ours[1]['bed_packing_fraction']:.4f} vs {theirs[1]['bed_packing_fraction']:.4f}")


if __name__ == "__main__":
    main()
