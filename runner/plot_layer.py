"""recoat plot DIR: pictures of a finished run from DIR/result.h5.

Writes DIR/layer-top.png (top view of the bed coloured by height), DIR/layer-side.png (side
view), DIR/packing_fraction.png (Phi_t heat map) and DIR/surface_profile.png (z_int heat map).
"""
import pathlib
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

out = pathlib.Path(sys.argv[1])
with h5py.File(out / "result.h5", "r") as h:
    pos = h["final/position"][()]
    rad = h["final/radius"][()]
    fields = {k: (h[f"fields/{k}/value"][0], dict(h[f"fields/{k}"].attrs)) for k in
              ("surface_profile", "packing_fraction", "packing_fraction_nominal")}
um = 1e6
x0, y0 = fields["packing_fraction"][1]["origin_x"], fields["packing_fraction"][1]["origin_y"]
prof, pa = fields["surface_profile"]
nominal = None
try:
    import json
    nominal = json.load(open(out / "metrics.json"))["nominal_thickness"]
except Exception:
    pass
floor = -(nominal or 0.0)
bed = (pos[:, 2] > floor - 1e-6) & (pos[:, 0] > -1e-4)
order = pos[:, 2].argsort()  # draw low to high: the top view shows the highest particles
pos, rad = pos[order], rad[order]
bed = bed[order]

def circles(ax, x, y, r, c, cmap, label):
    coll = EllipseCollection(2 * r * um, 2 * r * um, 0, units="xy", offsets=list(zip(x * um, y * um)),
                             transOffset=ax.transData, array=c, cmap=cmap)
    ax.add_collection(coll)
    ax.autoscale_view()
    ax.set_aspect("equal")
    plt.colorbar(coll, ax=ax, label=label, shrink=0.8)

fig, ax = plt.subplots(figsize=(12, 4))
circles(ax, pos[bed, 0], pos[bed, 1], rad[bed], (pos[bed, 2] - floor) * um, "viridis", "height above bed floor [um]")
ax.set(xlabel="x [um] (recoating direction)", ylabel="y [um]", title="Spread layer, top view")
fig.tight_layout()
fig.savefig(out / "layer-top.png", dpi=130)

fig, ax = plt.subplots(figsize=(12, 3))
circles(ax, pos[:, 0], pos[:, 2] - floor, rad, pos[:, 1] * um, "cividis", "y [um]")
if nominal:
    ax.axhline(nominal * um, color="k", lw=0.8, ls="--", label="t0")
    ax.legend(loc="upper right")
ax.set(xlabel="x [um]", ylabel="z above bed floor [um]", title="Side view (all particles)")
fig.tight_layout()
fig.savefig(out / "layer-side.png", dpi=130)

for key, label, cmap, scale in (("packing_fraction", "Phi_t", "magma", 1.0), ("surface_profile", "z_int [um]", "viridis", um)):
    value, a = fields[key]
    ny, nx = value.shape
    extent = [a["origin_x"] * um, (a["origin_x"] + nx * a["cell_x"]) * um, a["origin_y"] * um, (a["origin_y"] + ny * a["cell_y"]) * um]
    fig, ax = plt.subplots(figsize=(10, 3.5))
    im = ax.imshow(value * scale, origin="lower", extent=extent, cmap=cmap, aspect="equal")
    plt.colorbar(im, ax=ax, label=label, shrink=0.8)
    ax.set(xlabel="x [um]", ylabel="y [um]", title=f"{label}: mean {a['mean'] * scale:.3g}, std {a['std'] * scale:.3g}")
    fig.tight_layout()
    fig.savefig(out / f"{key}.png", dpi=130)
print(f"wrote {out}/layer-top.png, layer-side.png, packing_fraction.png, surface_profile.png")
