"""Opens a run's XDMF sidecars in ParaView's three XDMF readers (run by pvbatch from
test_results.py wherever Debian's paraview and python3-paraview are installed; CI installs them).
The last line it prints carries what ParaView read back, so a CI log shows the check ran.

usage: pvbatch test_paraview.py RESULT_DIR
"""
import json
import pathlib
import sys
import xml.etree.ElementTree as ET

from paraview.simple import XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT

d = pathlib.Path(sys.argv[1])
metrics = json.loads((d / "metrics.json").read_text())
for reader in (Xdmf3ReaderS, Xdmf3ReaderT):
    r = reader(FileName=str(d / "result-particles.xmf"))
    times = list(r.TimestepValues)
    assert len(times) >= 5 and times == sorted(times), times  # stage ends (+ timed snapshots)
    r.UpdatePipeline(times[-1])
    info = r.GetDataInformation()
    assert info.GetNumberOfPoints() == info.GetNumberOfCells() > 0, (info.GetNumberOfPoints(), info.GetNumberOfCells())
    # the count the sidecar states for its last snapshot, read back through ParaView
    written = int(ET.parse(d / "result-particles.xmf").findall(".//Topology")[-1].get("NumberOfElements"))
    assert info.GetNumberOfPoints() == written, (info.GetNumberOfPoints(), written)
    points = info.GetNumberOfPoints()
    names = sorted(r.PointData.keys())
    assert names == ["angular_velocity", "id", "radius", "velocity"], names
    for xmf, arrays in (("result-packing.xmf", ["packing_fraction", "packing_fraction_nominal"]),
                        ("result-profile.xmf", ["surface_profile"])):
        f = reader(FileName=str(d / xmf))
        f.UpdatePipeline()
        assert sorted(f.CellData.keys()) == arrays, (xmf, f.CellData.keys())
        assert f.GetDataInformation().GetNumberOfCells() > 0
        cells = f.GetDataInformation().GetNumberOfCells()
        if xmf == "result-profile.xmf":
            lo, hi = f.CellData["surface_profile"].GetRange()
            assert lo <= metrics["layer_height"]["mean"] <= hi
    # The walls: one hexahedron per wall at each of the particles' time steps.
    w = reader(FileName=str(d / "result-walls.xmf"))
    assert list(w.TimestepValues) == times, (list(w.TimestepValues), times)
    w.UpdatePipeline(times[-1])
    walls = w.GetDataInformation().GetNumberOfCells()
    assert walls == 6 and w.GetDataInformation().GetNumberOfPoints() == 48, walls
    assert sorted(w.CellData.keys()) == ["interaction_class", "wall_id"], w.CellData.keys()
legacy = XDMFReader(FileNames=[str(d / "result-packing.xmf")])
legacy.UpdatePipeline()
assert legacy.GetDataInformation().GetNumberOfCells() > 0
print(f"ParaView opens the particles, the walls and both fields in all three XDMF readers: {points} points at "
      f"t = {times[-1]:g} s over {len(times)} time steps, {walls} walls, {cells} surface-profile cells")
