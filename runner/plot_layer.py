"""recoat plot DIR: pictures of a finished run from DIR/result.h5.

Writes DIR/layer-top.png (top view of the bed coloured by height), DIR/layer-side.png (side
view with the walls and the blade), DIR/process.png (side views of the whole scene at the
settled reservoir, after the dose, mid-spread and at the end), DIR/packing_fraction.png (Phi_t
heat map) and DIR/surface_profile.png (z_int heat map).
"""
import pathlib
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

out = pathlib.Path(sys.argv[1])
with h5py.File(out / "result.h5", "r") as h:
    pos = h["final/position"][()]
    rad = h["final/radius"][()]
    fields = {k: (h[f"fields/{k}/value"][0], dict(h[f"fields/{k}"].attrs)) for k in
              ("surface_profile", "packing_fraction", "packing_fraction_nominal")}
    # Each stored step: its stage, particles and walls (box corners; files before walls: none).
    steps = []
    for name in sorted(h["particles"]):
        g = h[f"particles/{name}"]
        w = h.get(f"walls/{name}")
        walls = [] if w is None else list(zip(w["box_lo"][()], w["box_hi"][()]))
        steps.append((g.attrs.get("stage", b"").decode() if isinstance(g.attrs.get("stage", b""), bytes)
                      else str(g.attrs.get("stage", "")), float(g.attrs["time"]), g["position"][()],
                      g["radius"][()], walls))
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

def draw_walls(ax, walls, z_shift, x_range=None):
    """Boxes in grey in the x-z plane (planes have NaN corners and are left out)."""
    for lo, hi in walls:
        if any(v != v for v in (*lo, *hi)):
            continue
        x0, x1 = lo[0] * um, hi[0] * um
        if x_range:
            x0, x1 = max(x0, x_range[0]), min(x1, x_range[1])
            if x1 <= x0:
                continue
        ax.add_patch(Rectangle((x0, (lo[2] - z_shift) * um), x1 - x0, (hi[2] - lo[2]) * um,
                               facecolor="0.75", edgecolor="0.4", lw=0.6, zorder=0))


fig, ax = plt.subplots(figsize=(12, 3))
circles(ax, pos[:, 0], pos[:, 2] - floor, rad, pos[:, 1] * um, "cividis", "y [um]")
view = ax.get_xlim(), ax.get_ylim()
if steps:
    draw_walls(ax, steps[-1][4], floor, view[0])
    ax.set_xlim(*view[0])
    ax.set_ylim(min(view[1][0], -0.1 * (nominal or 1e-4) * um), view[1][1])
if nominal:
    ax.axhline(nominal * um, color="k", lw=0.8, ls="--", label="t0")
    ax.legend(loc="upper right")
ax.set(xlabel="x [um]", ylabel="z above bed floor [um]", title="Side view (all particles)")
fig.tight_layout()
fig.savefig(out / "layer-side.png", dpi=130)

# The process, as the paper draws it: the whole scene at four moments, coloured by height.
wanted = ["settle", "dose", "spread (midway)", "settle_layer"]
chosen = [next((st for st in steps if st[0] == w), None) for w in wanted]
chosen = [c for c in chosen if c is not None] or steps[-1:]
if chosen:
    z_all = [c[2][:, 2] for c in chosen if len(c[2])]
    z_lo, z_hi = (min(z.min() for z in z_all), max(z.max() for z in z_all)) if z_all else (0, 1)
    fig, axes = plt.subplots(len(chosen), 1, figsize=(12, 2.1 * len(chosen)), sharex=True, squeeze=False)
    for ax, (stage, t, p, r, walls) in zip(axes[:, 0], chosen):
        coll = EllipseCollection(2 * r * um, 2 * r * um, 0, units="xy", offsets=list(zip(p[:, 0] * um, (p[:, 2] - floor) * um)),
                                 transOffset=ax.transData, array=(p[:, 2] - floor) * um, cmap="viridis",
                                 clim=((z_lo - floor) * um, (z_hi - floor) * um))
        ax.add_collection(coll)
        draw_walls(ax, walls, floor)
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_ylim((z_lo - floor) * um - 150, (z_hi - floor) * um + 150)
        ax.set(ylabel="z [um]", title=f"{stage}, t = {t * 1e3:.0f} ms")
    axes[-1, 0].set_xlabel("x [um] (recoating direction); z above the bed floor; colour: height")
    fig.tight_layout()
    fig.savefig(out / "process.png", dpi=130)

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
print(f"wrote {out}/layer-top.png, layer-side.png, process.png, packing_fraction.png, surface_profile.png")
