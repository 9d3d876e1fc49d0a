"""recoat run end to end on a tiny bed: exit code, metrics.json against its schema, result.h5
contents, and every XDMF sidecar reference resolving to an HDF5 dataset of the stated shape.

usage: test_results.py RECOAT_BINARY SCHEMAS_DIR [--pvbatch PVBATCH]

With --pvbatch naming an executable, every sidecar is also opened in ParaView (test_paraview.py).
An empty --pvbatch, or none, skips that check and says so.
"""
import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import xml.etree.ElementTree as ET

import h5py
import jsonschema

args = argparse.ArgumentParser()
args.add_argument("recoat", type=pathlib.Path)
args.add_argument("schemas", type=pathlib.Path)
args.add_argument("--pvbatch", default="")
args = args.parse_args()
recoat, schemas = args.recoat, args.schemas
# A named pvbatch that is not an executable file is a broken set-up, not "ParaView absent".
if args.pvbatch:
    assert os.path.isfile(args.pvbatch) and os.access(args.pvbatch, os.X_OK), f"--pvbatch {args.pvbatch!r} is not an executable file"
spec = {"powder": {"particles": 900, "seed": 3}, "contact": {"surface_energy": 0.0},
        "bed": {"length": 1e-3, "width": 0.3e-3, "nominal_thickness": 100e-6, "reservoir_length": 1e-3,
                "overflow_length": 0.5e-3},
        "blade": {"speed": 0.02}, "metrics": {"window": {"x0": 0.2e-3, "x1": 0.8e-3}},
        "output": {"snapshot_interval": 0.05}}
with tempfile.TemporaryDirectory() as d:
    d = pathlib.Path(d)
    (d / "spec.json").write_text(json.dumps(spec))
    r = subprocess.run([recoat, "run", d / "spec.json", "-o", d / "out", "--threads", "1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "progress: stage 5/5 settle_layer 100%" in r.stderr, r.stderr  # plain progress lines off a terminal
    out = d / "out"
    metrics = json.loads((out / "metrics.json").read_text())
    jsonschema.validate(metrics, json.loads((schemas / "metrics.schema.json").read_text()))
    assert 0 < metrics["packing_fraction"]["mean"] < 0.74, metrics["packing_fraction"]
    assert 0 < metrics["layer_height"]["mean"] <= 100e-6 + 10e-6, metrics["layer_height"]
    assert metrics["particles"]["lost"] == 0 and metrics["particles"]["total"] == 900

    with h5py.File(out / "result.h5", "r") as h:
        assert json.loads(h.attrs["spec"]) == spec
        prof = h["fields/surface_profile/value"]
        # The 0.3 x 0.6 mm window in cells of the spec's default, which the metrics name.
        cell = json.loads((schemas / "recoating-spec.schema.json").read_text())["properties"]["metrics"]["properties"]["profile_cell"]["default"]
        assert metrics["resolution"]["profile_cell"] == cell, metrics["resolution"]
        assert prof.shape == (1, round(0.3e-3 / cell), round(0.6e-3 / cell)), (prof.shape, cell)
        assert abs(prof[()].mean() - metrics["layer_height"]["mean"]) < 1e-12
        assert h["fields/packing_fraction/value"].shape == (1, 3, 6)
        assert prof.compression == "gzip" and prof.chunks is not None
        final = h["final"]
        n = final["id"].shape[0]
        assert final["position"].shape == (n, 3) and final["radius"].shape == (n,)
        assert final["position"].attrs["units"] == b"m" or final["position"].attrs["units"] == "m"
        groups = sorted(h["particles"])
        stages = [h["particles"][k].attrs["stage"] for k in groups]
        stages = [s.decode() if isinstance(s, bytes) else s for s in stages]
        assert [s for s in stages if "timed" not in s] == ["settle", "dose", "settle_dose", "spread (midway)", "spread",
                                                           "settle_layer"], stages
        timed = [h["particles"][k].attrs["time"] for k, s in zip(groups, stages) if "timed" in s]
        times = [h["particles"][k].attrs["time"] for k in groups]
        assert times == sorted(times), times  # snapshots in time order
        total = metrics["run"]["simulated_time"]
        assert len(timed) == int(total / 0.05), (len(timed), total)  # one every 50 ms
        assert all(abs(t - 0.05 * (i + 1)) < 0.0021 for i, t in enumerate(timed)), timed  # within a 500-step chunk
        # The walls at every stored step, where the spec puts them at t = 0 (x: the recoating
        # direction; the bed spans [0, L], its floor's top at -t0, the blade's lower edge at the gap).
        assert sorted(h["walls"]) == groups, (sorted(h["walls"]), groups)
        w0 = h["walls"][groups[0]]
        names = w0.attrs["names"]
        names = (names.decode() if isinstance(names, bytes) else names).split(",")
        assert names == ["reservoir_piston", "reservoir_wall", "bed_left_wall", "bed_floor", "bed_right_wall", "blade"], names
        lo, hi = w0["box_lo"][()], w0["box_hi"][()]
        L, t0, gap, wall = 1e-3, 100e-6, 10e-6, 100e-6  # the spec above, and the defaults it keeps
        floor = names.index("bed_floor")
        assert abs(lo[floor][0]) < 1e-15 and abs(hi[floor][0] - L) < 1e-15 and abs(hi[floor][2] + t0) < 1e-15, (lo[floor], hi[floor])
        right = names.index("bed_right_wall")
        assert abs(lo[right][0] - L) < 1e-15 and abs(hi[right][0] - (L + wall)) < 1e-15 and abs(hi[right][2]) < 1e-15
        blade = names.index("blade")
        assert abs(lo[blade][2] - gap) < 1e-15 and hi[blade][0] <= -wall - 1e-3 + 1e-15, (lo[blade], hi[blade])
        assert w0["points"].shape == (8 * len(names), 3) and w0["connectivity"].shape == (len(names), 8)
        # Within the spread the blade moves by V_B times the time between two snapshots.
        at = {s: k for k, s in zip(groups, stages)}
        a, b = h["walls"][at["spread (midway)"]], h["walls"][at["spread"]]
        dt = b.attrs["time"] - a.attrs["time"]
        dx = b["box_lo"][blade][0] - a["box_lo"][blade][0]
        assert dt > 0 and abs(dx - 0.02 * dt) < 1e-9, (dx, 0.02 * dt)
        # The piston rose by the dose between the settle and the dose; nothing else moved.
        piston = names.index("reservoir_piston")
        s0, s1 = h["walls"][at["settle"]]["box_lo"][()], h["walls"][at["dose"]]["box_lo"][()]
        assert s1[piston][2] > s0[piston][2] and abs(s1[blade] - s0[blade]).max() == 0
        # Every sidecar DataItem points at a dataset of the declared shape.
        for xmf in out.glob("*.xmf"):
            for item in ET.parse(xmf).iter("DataItem"):
                if item.get("Format") != "HDF":
                    continue
                file, path = item.text.strip().split(":")
                assert file == "result.h5", item.text
                dims = tuple(int(x) for x in item.get("Dimensions").split())
                assert h[path].shape == dims, (xmf.name, path, h[path].shape, dims)
    assert not list(out.glob(".*.tmp")), "temporary files left behind"
    # analyze on our own result.h5 reproduces the run's metrics (floor at -t0, same window).
    r = subprocess.run([recoat, "analyze", out / "result.h5", "--nominal-thickness", "100e-6", "--floor", "-100e-6",
                        "--window", "0.2e-3:0.8e-3,0:0.3e-3", "--periodic-y", "0.3e-3", "-o", d / "re"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    again = json.loads((d / "re" / "metrics.json").read_text())
    for key in ("packing_fraction", "layer_height"):
        assert abs(again[key]["mean"] - metrics[key]["mean"]) < 1e-9 * max(1, abs(metrics[key]["mean"])), (key, again[key], metrics[key])
    r = subprocess.run([recoat, "plot", out], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for png in ("layer-top.png", "layer-side.png", "process.png", "packing_fraction.png", "surface_profile.png"):
        assert (out / png).stat().st_size > 10000, png  # a real picture, not an empty canvas
    if args.pvbatch:
        r = subprocess.run([args.pvbatch, str(pathlib.Path(__file__).with_name("test_paraview.py")), out],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        seen = r.stdout.strip().splitlines()[-1]
        # The 3D pictures through pvbatch (tools/render.sh, on a private Xvfb here).
        r = subprocess.run([recoat, "render", out], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        for png in ("render-top.png", "render-side.png"):
            assert (out / png).stat().st_size > 20000, png
        print(seen + "; recoat render drew render-top.png and render-side.png")
    else:
        print("ParaView check skipped: pvbatch not found (scripts/test.sh installs it unless RECOAT_WITH_PARAVIEW=0)")
print("recoat run results check passed")
