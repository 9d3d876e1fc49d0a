#!/usr/bin/env python3
"""recoat against LAMMPS (Debian's lammps package) on the identical settling scene.

usage: lammps_compare.py SETTLE_BENCH OUT.json [--particles N] [--steps S] [--spread-steps S] [--repeat R]
The same particle set (settle_bench --write-lammps), hooke + linear_history with damping tsuji
0.304421 (e = 0.4), no tension cut-off and the Cundall-Strack slip rule on our side (what LAMMPS'
models do), the same time step and skin. recoat with 1 and 2 OpenMP threads, LAMMPS with 1 and 2
MPI ranks (Debian's build has no OpenMP package). Reports ns per particle-step, the ratio of wall
times and both codes' settled bed height and packing fraction.

--repeat R runs every configuration R times, round-robin (recoat 1, 2 threads, LAMMPS 1, 2 ranks,
then again), and reports each one's fastest wall time with all of them listed: this VM's speed
drifts by tens of per cent within minutes, and a single pair of runs can land on either side.

Then spreading (unless --spread-steps 0): recoat's settled bed (2 threads) is the start of both
codes' runs (settle_bench --spread, lammps/spread.in): a 200 um blade box spanning y, lower edge
60 um above the floor, moves along x at 10 mm/s (LAMMPS: a block region with `move`, a
wall/gran/region wall with the same law). Compared: wall times, and the powder the blade leaves
behind it, as the particle volume per unit area (the layer's effective thickness) in the strip its
trailing face has crossed (25 um clear of either end).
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


def box_of(data_file):
    lo, hi = {}, {}
    for line in open(data_file):
        m = re.match(r"\s*(\S+)\s+(\S+)\s+([xyz])lo\s+[xyz]hi", line)
        if m:
            lo[m.group(3)], hi[m.group(3)] = float(m.group(1)), float(m.group(2))
        if line.startswith("Atoms"):
            break
    return lo, hi


def layer_behind(xyzr, x_from, x_to, width):
    """Particle volume per unit area with centres in x_from <= x < x_to [m], and their count
    (0 for a strip too short to hold any: the blade must travel more than 50 um)."""
    if x_to <= x_from:
        return {"layer_thickness": 0.0, "layer_particles": 0}
    sel = [r for x, _, _, r in xyzr if x_from <= x < x_to]
    return {"layer_thickness": sum(4 / 3 * math.pi * r ** 3 for r in sel) / ((x_to - x_from) * width),
            "layer_particles": len(sel)}


def read_csv(path):
    rows = open(path).read().splitlines()[1:]
    return [tuple(map(float, l.split(","))) for l in rows]


def run_lammps(script, variables, ranks, tmp, tag):
    dump = os.path.join(tmp, f"{tag}-{ranks}.dump")
    log_file = os.path.join(tmp, f"{tag}-{ranks}.log")
    cmd = ["lmp", "-in", os.path.join(HERE, "lammps", script)]
    for k, v in dict(variables, OUT=dump).items():
        cmd += ["-var", k, str(v)]
    cmd += ["-log", log_file, "-screen", "none"]
    if ranks > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + cmd
    subprocess.run(cmd, check=True, capture_output=True)
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+) on", open(log_file).read()).group(1))
    rows, side = lammps_dump(dump)
    return loop, rows, side


def rounds(configs, repeat):
    """Calls each config `repeat` times, round-robin; per config the run with the smallest wall
    time, with every wall time listed (this VM's speed drifts within minutes)."""
    best, walls = [None] * len(configs), [[] for _ in configs]
    for _ in range(repeat):
        for k, f in enumerate(configs):
            r = f()
            walls[k].append(round(r["wall_time"], 3))
            if best[k] is None or r["wall_time"] < best[k]["wall_time"]:
                best[k] = r
    for k, run in enumerate(best):
        run["wall_times"] = walls[k]
    return best


def settle_bench(a, env, threads, steps, extra):
    r = subprocess.run([a.bench, "--particles", str(a.particles), "--threads", str(threads), "--gamma", "0",
                        "--steps", str(steps), "--skin", str(a.skin), "--cutoff", "0", "--slip", "cs"] + extra,
                       capture_output=True, text=True, check=True, env=env)
    return json.loads(r.stdout)[0]


def spread(a, tmp, env, settled):
    data = os.path.join(tmp, "spread.data")
    gap, speed, thickness, x0_fraction = 60e-6, 0.01, 200e-6, 0.1  # settle_bench's Blade defaults
    state = {}

    def ours(t):
        final = os.path.join(tmp, f"ours-spread-{t}.csv")
        run = settle_bench(a, env, t, a.spread_steps, ["--spread", settled, "--blade-gap", str(gap), "--blade-speed",
                                                       str(speed), "--write-lammps", data, "--write-final", final])
        lo, hi = box_of(data)
        side = hi["x"] - lo["x"]
        bx0 = x0_fraction * side
        travel = speed * run["time_step"] * a.spread_steps
        state.update(dt=run["time_step"], side=side, n=run["particles"], travel=travel,
                     strip=(bx0 + 25e-6, bx0 + travel - 25e-6),  # crossed by the trailing face
                     variables={"DATA": data, "DT": repr(run["time_step"]), "SKIN": repr(a.skin),
                                "STEPS": a.spread_steps, "BX0": repr(bx0), "BX1": repr(bx0 + thickness),
                                "YLO": repr(lo["y"] - 1e-3), "YHI": repr(hi["y"] + 1e-3), "GAP": repr(gap),
                                "ZTOP": repr(hi["z"]), "SPEED": repr(speed)})
        run.update(layer_behind(read_csv(final), *state["strip"], side))
        return run

    def theirs(ranks):
        loop, rows, _ = run_lammps("spread.in", state["variables"], ranks, tmp, "lammps-spread")
        t = {"code": "lammps", "ranks": ranks, "particles": len(rows), "steps": a.spread_steps,
             "time_step": state["dt"], "wall_time": loop,
             "ns_per_particle_step": 1e9 * loop / (a.spread_steps * state["n"])}
        t.update(layer_behind(rows, *state["strip"], state["side"]))
        return t

    o1, o2, t1, t2 = rounds([lambda: ours(1), lambda: ours(2), lambda: theirs(1), lambda: theirs(2)], a.repeat)
    return {"scene": f"spread {state['n']} particles, {a.spread_steps} steps ({state['travel'] * 1e3:.2f} mm of "
                     f"blade travel), blade gap {gap * 1e6:.0f} um, {speed * 1e3:.0f} mm/s, gamma 0",
            "repeat": a.repeat, "strip": state["strip"], "recoat": [o1, o2], "lammps": [t1, t2],
            "speedup_1": t1["wall_time"] / o1["wall_time"], "speedup_2": t2["wall_time"] / o2["wall_time"],
            "layer_thickness_rel_diff": o2["layer_thickness"] / t2["layer_thickness"] - 1 if t2["layer_thickness"] else None}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    ap.add_argument("out")
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--skin", type=float, default=5e-6)
    ap.add_argument("--spread-steps", type=int, default=-1, help="spreading steps (default: --steps; 0: none)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per configuration, round-robin; the fastest counts")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="recoat-lammps-")
    data = os.path.join(tmp, "bed.data")
    env = dict(os.environ, OMP_WAIT_POLICY="ACTIVE")
    state = {}

    def ours(t):
        run = settle_bench(a, env, t, a.steps, ["--write-lammps", data, "--write-final", os.path.join(tmp, f"ours-{t}.csv")])
        state["dt"] = run["time_step"]
        return run

    def theirs(ranks):
        variables = {"DATA": data, "DT": repr(state["dt"]), "SKIN": repr(a.skin), "STEPS": a.steps}
        loop, rows, side = run_lammps("settle.in", variables, ranks, tmp, "lammps")
        t = {"code": "lammps", "ranks": ranks, "particles": len(rows), "steps": a.steps, "time_step": state["dt"],
             "wall_time": loop, "ns_per_particle_step": 1e9 * loop / (a.steps * a.particles)}
        t.update(bed(rows, side))
        return t

    o1, o2, t1, t2 = rounds([lambda: ours(1), lambda: ours(2), lambda: theirs(1), lambda: theirs(2)], a.repeat)
    ours_runs, their_runs = [o1, o2], [t1, t2]
    result = {"scene": f"settle {a.particles} particles, {a.steps} steps, gamma 0", "skin": a.skin,
              "repeat": a.repeat, "recoat": ours_runs, "lammps": their_runs,
              "speedup_1": t1["wall_time"] / o1["wall_time"],
              "speedup_2": t2["wall_time"] / o2["wall_time"],
              "bed_height_rel_diff": o2["bed_height"] / t2["bed_height"] - 1,
              "packing_fraction_diff": o2["bed_packing_fraction"] - t2["bed_packing_fraction"]}
    if a.spread_steps < 0:
        a.spread_steps = a.steps
    if a.spread_steps > 0:
        result["spread"] = spread(a, tmp, env, os.path.join(tmp, "ours-2.csv"))
    json.dump(result, open(a.out, "w"), indent=2)
    ours, theirs = ours_runs, their_runs
    print(f"settle {a.particles} x {a.steps} (best of {a.repeat}): recoat {ours[0]['ns_per_particle_step']:.0f} / {ours[1]['ns_per_particle_step']:.0f} ns, "
          f"LAMMPS {theirs[0]['ns_per_particle_step']:.0f} / {theirs[1]['ns_per_particle_step']:.0f} ns per particle-step (1 / 2); "
          f"speed-up {result['speedup_1']:.2f} / {result['speedup_2']:.2f}; bed height {ours[1]['bed_height']*1e6:.1f} vs "
          f"{theirs[1]['bed_height']*1e6:.1f} um, packing {ours[1]['bed_packing_fraction']:.4f} vs {theirs[1]['bed_packing_fraction']:.4f}")
    if "spread" in result:
        sp = result["spread"]
        o, t = sp["recoat"], sp["lammps"]
        print(f"{sp['scene']}: recoat {o[0]['ns_per_particle_step']:.0f} / {o[1]['ns_per_particle_step']:.0f} ns, "
              f"LAMMPS {t[0]['ns_per_particle_step']:.0f} / {t[1]['ns_per_particle_step']:.0f} ns per particle-step "
              f"(1 / 2); speed-up {sp['speedup_1']:.2f} / {sp['speedup_2']:.2f}; layer left behind "
              f"{o[1]['layer_thickness']*1e6:.1f} vs {t[1]['layer_thickness']*1e6:.1f} um")


if __name__ == "__main__":
    main()
