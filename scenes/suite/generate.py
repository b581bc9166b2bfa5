#!/usr/bin/env python3
"""Writes the scene suite's scene files (scenes/veach-mis.json, door-ajar.json, caustic.json).

The geometry is derived here rather than typed in, so that it can be checked and changed:
run `python3 scenes/suite/generate.py` from the repository root (it overwrites only those three
files). Every surface is one-sided (grdf's Lambert and Phong reflect on the side their normal
faces); a quad's normal is edge_u x edge_v.
"""

import json
import math
import os

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def mul(a, s):
    return [a[i] * s for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    length = math.sqrt(sum(x * x for x in a))
    return [x / length for x in a]


def r6(v):
    return [round(x, 6) for x in v]


def quad(name, material, origin, u, v, emission=None):
    """A parallelogram; its normal is u x v."""
    q = {"type": "quad", "name": name, "material": material,
         "origin": r6(origin), "edge_u": r6(u), "edge_v": r6(v)}
    if emission is not None:
        q["emission"] = emission
    return q


def box(name, material, lo, hi, inward=False, skip=()):
    """The six faces of an axis-aligned box, facing out (or in, for a room); faces named in
    `skip` (-x, +x, -y, +y, -z, +z) are left out."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    dx, dy, dz = [x1 - x0, 0, 0], [0, y1 - y0, 0], [0, 0, z1 - z0]
    faces = {
        "-x": ([x0, y0, z0], dz, dy), "+x": ([x1, y0, z0], dy, dz),
        "-y": ([x0, y0, z0], dx, dz), "+y": ([x0, y1, z0], dz, dx),
        "-z": ([x0, y0, z0], dy, dx), "+z": ([x0, y0, z1], dx, dy),
    }
    out = []
    for key, (o, u, v) in faces.items():
        if key in skip:
            continue
        if inward:
            u, v = v, u
        out.append(quad(f"{name}{key}", material, o, u, v))
    return out


def check_normals(shapes, expect):
    for s in shapes:
        if s["type"] == "quad" and s["name"] in expect:
            n = norm(cross(s["edge_u"], s["edge_v"]))
            e = expect[s["name"]]
            assert sum(n[i] * e[i] for i in range(3)) > 0.99, (s["name"], n, e)


def write(name, scene):
    path = os.path.join(ROOT, "scenes", name)
    with open(path, "w") as f:
        json.dump(scene, f, indent=1)
        f.write("\n")
    print("wrote", os.path.relpath(path, ROOT))


def veach_mis():
    """Veach's thesis Fig. 9.2: four glossy plates, four spherical lights of equal power."""
    camera = [0.0, 2.0, 15.0]
    light_row = [0.0, 0.0, 0.0]
    shapes = []
    materials = {
        "background": {"type": "lambert", "albedo": [0.1, 0.1, 0.1]},
        "black": {"type": "lambert", "albedo": [0.0, 0.0, 0.0]},
    }
    # Plates from the back (smoothest) to the front (roughest); each is tilted so that the
    # mirror direction of the camera ray through its centre points at the lights.
    exponents = [10000, 1000, 150, 40]
    for k, n_exp in enumerate(exponents):
        c = [0.0, -1.8 - 0.7 * k, 0.2 + 1.2 * k]
        n = norm(add(norm(sub(camera, c)), norm(sub(light_row, c))))
        t = cross(n, [1.0, 0.0, 0.0])  # in the plate, across x; x̂ × t = n
        depth = 1.2
        origin = sub(sub(c, [4.0, 0.0, 0.0]), mul(t, depth / 2))
        mat = f"plate{k + 1}"
        materials[mat] = {"type": "phong", "kd": [0.03, 0.03, 0.03], "ks": [0.75, 0.75, 0.75],
                          "n": n_exp}
        shapes.append(quad(mat, mat, origin, [8.0, 0.0, 0.0], mul(t, depth)))
    # Lights: radius r, radiance 1/r² (equal power).
    for x, r in zip([-3.75, -1.25, 1.25, 3.75], [1 / 30, 0.1, 0.3, 0.9]):
        shapes.append({"type": "sphere", "name": f"light-r{r:.3g}", "material": "black",
                       "center": [x, 0.0, 0.0], "radius": round(r, 6),
                       "emission": [round(1 / r**2, 4)] * 3})
    # Dark diffuse floor and back wall, a weak fill light above the camera.
    shapes.append(quad("floor", "background", [-10, -4.6, -4], [0, 0, 24], [20, 0, 0]))
    shapes.append(quad("back", "background", [-10, -4.6, -4], [20, 0, 0], [0, 14, 0]))
    shapes.append({"type": "sphere", "name": "fill", "material": "black",
                   "center": [0.0, 8.0, 12.0], "radius": 0.5, "emission": [1.5, 1.5, 1.5]})
    check_normals(shapes, {"floor": [0, 1, 0], "back": [0, 0, 1]})
    return {
        "camera": {"position": camera, "look_at": [0.0, -2.18, 2.5], "up": [0.0, 1.0, 0.0],
                   "fov_deg": 32.0, "fov_axis": "horizontal", "width": 320, "height": 240},
        "materials": materials,
        "shapes": shapes,
    }


def door_ajar():
    """After Veach's thesis ch. 10: the camera's room is lit only through a door opened a few
    degrees onto a lit room."""
    W, H = 2.0, 2.6           # half width and height of both rooms
    T = 0.1                   # wall thickness: the wall spans z in [0, T]
    DW, DH = 0.45, 2.05       # half width and height of the doorway
    shapes = []
    # Room A (camera): z in [T, 5]; room B (light): z in [-4, 0]. Inward faces; the faces at
    # the dividing wall are built around the doorway below.
    shapes += box("room-a", "wall", [-W, 0, T], [W, H, 5.0], inward=True, skip=("-z",))
    shapes += box("room-b", "wall", [-W, 0, -4.0], [W, H, 0.0], inward=True, skip=("+z",))
    for z, sign, room in [(T, 1, "a"), (0.0, -1, "b")]:
        # Wall faces around the hole; normal +z into room A, -z into room B.
        parts = [([-W, 0, z], [W - DW, 0, 0], [0, H, 0]),
                 ([DW, 0, z], [W - DW, 0, 0], [0, H, 0]),
                 ([-DW, DH, z], [2 * DW, 0, 0], [0, H - DH, 0])]
        for i, (o, u, v) in enumerate(parts):
            if sign < 0:
                u, v = v, u
            shapes.append(quad(f"wall-{room}{i}", "wall", o, u, v))
    # Jambs and lintel inside the doorway (facing into the opening).
    shapes.append(quad("jamb-left", "wall", [-DW, 0, 0], [0, DH, 0], [0, 0, T]))
    shapes.append(quad("jamb-right", "wall", [DW, 0, 0], [0, 0, T], [0, DH, 0]))
    shapes.append(quad("lintel", "wall", [-DW, DH, 0], [2 * DW, 0, 0], [0, 0, T]))
    # The door: a 4 cm slab hinged at (DW, *, 0), swung into room B by ANGLE degrees.
    angle = math.radians(10.0)
    along = [-math.cos(angle), 0.0, -math.sin(angle)]   # hinge → latch
    thick = [-math.sin(angle), 0.0, math.cos(angle)]     # towards room A when closed
    hinge = [DW, 0.0, 0.0]
    dw, dt = 2 * DW - 0.01, 0.04
    # Corners: hinge side at the wall face, slab extending into room B (−thick).
    o = sub(hinge, mul(thick, dt))
    u, v, w = mul(along, dw), [0.0, DH - 0.01, 0.0], mul(thick, dt)
    faces = [
        ("door-b", o, u, v),                      # faces room B (−thick)
        ("door-a", add(o, w), v, u),              # faces room A (+thick)
        ("door-latch", add(o, u), w, v),          # the latch edge (along)
        ("door-hinge", o, v, w),                  # hinge edge (−along)
        ("door-top", add(o, v), u, w),            # top (+y)
        ("door-bottom", o, w, u),                 # bottom (−y)
    ]
    for name, oo, uu, vv in faces:
        shapes.append(quad(name, "door", oo, uu, vv))
    # The light: a ceiling panel at the back of room B, on the hinge side, where no line of
    # sight through the gap (which opens towards room B's latch side, x < 0) reaches it.
    shapes.append(quad("light", "black", [0.5, H - 0.01, -3.8], [1.0, 0, 0], [0, 0, 0.8],
                       emission=[150.0, 135.0, 112.5]))
    check_normals(shapes, {
        "wall-a0": [0, 0, 1], "wall-b0": [0, 0, -1], "jamb-left": [1, 0, 0],
        "jamb-right": [-1, 0, 0], "lintel": [0, -1, 0], "light": [0, -1, 0],
        "room-a+y": [0, -1, 0], "room-a-y": [0, 1, 0], "room-b-x": [1, 0, 0],
        "door-a": thick, "door-b": mul(thick, -1), "door-latch": along,
        "door-hinge": mul(along, -1), "door-top": [0, 1, 0], "door-bottom": [0, -1, 0],
    })
    return {
        "camera": {"position": [1.4, 1.5, 4.7], "look_at": [-0.2, 0.9, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov_deg": 62.0, "fov_axis": "horizontal", "width": 256, "height": 256},
        "materials": {
            "wall": {"type": "lambert", "albedo": [0.75, 0.73, 0.7]},
            "door": {"type": "lambert", "albedo": [0.55, 0.4, 0.3]},
            "black": {"type": "lambert", "albedo": [0.0, 0.0, 0.0]},
        },
        "shapes": shapes,
    }


def caustic():
    """A glass sphere on a diffuse floor under a small, bright area light to one side."""
    shapes = [
        quad("floor", "floor", [-3, 0, -3], [0, 0, 6], [6, 0, 0]),
        quad("back", "wall", [-3, 0, -3], [6, 0, 0], [0, 4, 0]),
        {"type": "sphere", "name": "glass", "material": "glass", "center": [0.0, 0.5, 0.0],
         "radius": 0.5},
        # 0.2 m square, facing the sphere from above and to the right.
        quad("light", "black", [2.336, 2.577, -0.1], [0.128, -0.154, 0.0], [0, 0, 0.2],
             emission=[600.0, 560.0, 480.0]),
    ]
    # The light's normal points at the sphere (down and to the left).
    ln = norm(cross(shapes[3]["edge_u"], shapes[3]["edge_v"]))
    to_sphere = norm(sub([0.0, 0.5, 0.0], [2.4, 2.5, 0.0]))
    assert sum(ln[i] * to_sphere[i] for i in range(3)) > 0.95, ln
    check_normals(shapes, {"floor": [0, 1, 0], "back": [0, 0, 1]})
    return {
        "camera": {"position": [0.2, 1.9, 3.6], "look_at": [-0.35, 0.25, 0.0],
                   "up": [0.0, 1.0, 0.0], "fov_deg": 40.0, "fov_axis": "smaller",
                   "width": 256, "height": 256},
        "materials": {
            "floor": {"type": "lambert", "albedo": [0.7, 0.7, 0.7]},
            "wall": {"type": "lambert", "albedo": [0.6, 0.6, 0.6]},
            "glass": {"type": "glass", "ior": 1.5},
            "black": {"type": "lambert", "albedo": [0.0, 0.0, 0.0]},
        },
        "shapes": shapes,
    }


if __name__ == "__main__":
    write("veach-mis.json", veach_mis())
    write("door-ajar.json", door_ajar())
    write("caustic.json", caustic())
