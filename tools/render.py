"""pvbatch script: the final powder layer of a run in 3D, as the paper's top and side views show
it: spheres of each particle's radius coloured by height above the bed floor, with the walls.

usage: pvbatch tools/render.py RESULT_DIR [WIDTH HEIGHT]
(`recoat render RESULT_DIR` runs it through tools/render.sh, on a private Xvfb where there is
no display.)
Writes RESULT_DIR/render-top.png and RESULT_DIR/render-side.png (default 2400 x 900 pixels).
"""
import json
import pathlib
import sys

from paraview.simple import (Calculator, ColorBy, Glyph, GetActiveViewOrCreate, GetColorTransferFunction,
                             GetScalarBar, Hide, Render, SaveScreenshot, Show, Xdmf3ReaderT)

import h5py  # noqa: E402  (Debian's pvbatch runs the system python3, where python3-h5py is)

d = pathlib.Path(sys.argv[1])
width, height = (int(sys.argv[2]), int(sys.argv[3])) if len(sys.argv) > 3 else (2400, 900)
t0 = json.loads((d / "metrics.json").read_text())["nominal_thickness"]
# The bed: x from its floor box, y across the particles (the periodic width).
with h5py.File(d / "result.h5", "r") as h:
    last = sorted(h["walls"])[-1]
    names = h[f"walls/{last}"].attrs["names"]
    names = (names.decode() if isinstance(names, bytes) else str(names)).split(",")
    floor = names.index("bed_floor")
    bed_x0, bed_x1 = h[f"walls/{last}/box_lo"][floor][0], h[f"walls/{last}/box_hi"][floor][0]
    y = h["final/position"][:, 1]
    bed_y0, bed_y1 = float(y.min()), float(y.max())

particles = Xdmf3ReaderT(FileName=str(d / "result-particles.xmf"))
t_end = list(particles.TimestepValues)[-1]
view = GetActiveViewOrCreate("RenderView")
view.ViewTime = t_end
view.ViewSize = [width, height]
view.UseColorPaletteForBackground = 0
view.Background = [1, 1, 1]
view.OrientationAxesVisibility = 0

# Height above the bed floor (z = -t0), in micrometres, for the colour map.
lifted = Calculator(Input=particles, ResultArrayName="height_um", Function=f"(coordsZ + {t0}) * 1e6")
# The glyph sphere has radius 0.5: scaled by 2 r it is the particle.
diam = Calculator(Input=lifted, ResultArrayName="diameter", Function="2 * radius")
spheres = Glyph(Input=diam, GlyphType="Sphere")
spheres.ScaleArray = ["POINTS", "diameter"]
spheres.ScaleFactor = 1.0
spheres.GlyphMode = "All Points"
spheres.GlyphType.ThetaResolution = 16
spheres.GlyphType.PhiResolution = 12
shown = Show(spheres, view)
ColorBy(shown, ("POINTS", "height_um"))
lut = GetColorTransferFunction("height_um")
lut.ApplyPreset("Viridis (matplotlib)", True)
lut.RescaleTransferFunction(0.0, 1.5 * t0 * 1e6)
bar = GetScalarBar(lut, view)
bar.Title = "height above the bed floor [um]"
bar.ComponentTitle = ""
bar.TitleColor = bar.LabelColor = [0, 0, 0]
bar.WindowLocation = "Any Location"
bar.Orientation = "Vertical"
bar.Position = [0.89, 0.1]
bar.ScalarBarLength = 0.8
shown.SetScalarBarVisibility(view, True)

walls = Xdmf3ReaderT(FileName=str(d / "result-walls.xmf"))
wall_look = Show(walls, view)
ColorBy(wall_look, None)
wall_look.DiffuseColor = [0.62, 0.62, 0.62]
wall_look.AmbientColor = [0.62, 0.62, 0.62]
Hide(particles, view)

# Parallel projections of the bed, from above and from the front (looking along +y, a little
# from above), framed on the bed and the layer's height.
bounds = [bed_x0, bed_x1, bed_y0, bed_y1, -t0, 0.5 * t0]
Render(view)  # the first render places the camera on everything shown; ours is set after it
centre = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]), 0.5 * (bounds[4] + bounds[5])]
for name, direction, up in (("top", (0, 0, 1), (0, 1, 0)), ("side", (0, -1, 0.35), (0, 0, 1))):
    view.CameraFocalPoint = centre
    view.CameraPosition = [c + 0.01 * e for c, e in zip(centre, direction)]
    view.CameraViewUp = list(up)
    view.CameraParallelProjection = 1
    view.ResetCamera(bounds)
    # The bed's length fills most of the picture's width, the colour bar the rest.
    view.CameraParallelScale = 0.68 * (bounds[1] - bounds[0]) * height / width
    view.CameraFocalPoint = [centre[0] + 0.1 * (bounds[1] - bounds[0])] + list(view.CameraFocalPoint)[1:]
    view.CameraPosition = [c + 0.01 * e for c, e in zip(view.CameraFocalPoint, direction)]
    Render(view)
    out = d / f"render-{name}.png"
    SaveScreenshot(str(out), view, ImageResolution=[width, height])
    print(f"wrote {out}")
