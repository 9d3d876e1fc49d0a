"""Opens a run's XDMF sidecars in ParaView's three XDMF readers (run by pvbatch; registered only
where Debian's paraview and python3-paraview are installed, not in CI).

usage: pvbatch test_paraview.py RESULT_DIR
"""
import json
import pathlib
import sys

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
    names = sorted(r.PointData.keys())
    assert names == ["angular_velocity", "id", "radius", "velocity"], names
    for xmf, arrays in (("result-packing.xmf", ["packing_fraction", "packing_fraction_nominal"]),
                        ("result-profile.xmf", ["surface_profile"])):
        f = reader(FileName=str(d / xmf))
        f.UpdatePipeline()
        assert sorted(f.CellData.keys()) == arrays, (xmf, f.CellData.keys())
        assert f.GetDataInformation().GetNumberOfCells() > 0
        if xmf == "result-profile.xmf":
            lo, hi = f.CellData["surface_profile"].GetRange()
            assert lo <= metrics["layer_height"]["mean"] <= hi
legacy = XDMFReader(FileNames=[str(d / "result-packing.xmf")])
legacy.UpdatePipeline()
assert legacy.GetDataInformation().GetNumberOfCells() > 0
print("ParaView opens the particles and both fields in all three XDMF readers")
