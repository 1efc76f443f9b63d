"""3D models of every class, in millimetres, built from ray-castable solids.

Object frame: z up (the table normal), centred near the origin.  Each builder
draws its instance's proportions from ``g`` (sizes, curvature), so instances of
a class differ in shape as well as colour.  Returns the solids and a bounding
radius (for framing the crop).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from udm.data.synthetic.raycast import Solid, box, cylinder, ellipsoid, halfspace, rotation

Model = tuple[list[Solid], float]


def _j(g: np.random.Generator, value: float, spread: float = 0.12) -> float:
    return float(value * (1 + g.uniform(-spread, spread)))


def _radius(*extents: float) -> float:
    return float(np.linalg.norm(extents))


# ---- toy blocks -----------------------------------------------------------


def arch(g) -> Model:
    w, d, h = _j(g, 60), _j(g, 30), _j(g, 40)
    r = _j(g, 0.30, 0.1) * w
    body = box((0, 0, 0), (w / 2, d / 2, h / 2))
    hole = cylinder((0, 0, -h / 2), r, r, d, rotation("x", np.pi / 2))
    return [Solid((body,), "plastic", ((hole,),))], _radius(w / 2, d / 2, h / 2)


def cube(g) -> Model:
    s = _j(g, 22)
    return [Solid((box((0, 0, 0), (s, s, s)),), "plastic")], _radius(s, s, s)


def cuboid(g) -> Model:
    a, b, c = _j(g, 38), _j(g, 16), _j(g, 13)
    return [Solid((box((0, 0, 0), (a, b, c)),), "plastic")], _radius(a, b, c)


def cylinder_block(g) -> Model:
    r, h = _j(g, 16), _j(g, 30)
    return [Solid((cylinder((0, 0, 0), r, r, h),), "plastic")], _radius(r, h)


def semicylinder(g) -> Model:
    r, length = _j(g, 28), _j(g, 18)
    body = cylinder((0, 0, -r / 2), r, r, length, rotation("x", np.pi / 2))
    return [Solid((body, halfspace((0, 0, -1), r / 2)), "plastic")], _radius(r, length)


def triangle(g) -> Model:
    w, d, h = _j(g, 30), _j(g, 16), _j(g, 30)
    planes = (
        halfspace((0, 0, -1), h / 2),  # base
        halfspace((0, 1, 0), d),
        halfspace((0, -1, 0), d),
        halfspace((-h, 0, w), w * h / 2),
        halfspace((h, 0, w), w * h / 2),  # sloped faces
    )
    return [Solid(planes, "plastic")], _radius(w, d, h / 2)


# ---- produce --------------------------------------------------------------


def _chain(centers, radii, material, rots=None) -> list[Solid]:
    rots = rots or [None] * len(centers)
    return [Solid((ellipsoid(c, r, rot),), material) for c, r, rot in zip(centers, radii, rots)]


def banana(g) -> Model:
    length, bend, thick = _j(g, 90), _j(g, 1.2, 0.25), _j(g, 14)
    n = 25
    ang = np.linspace(-bend / 2, bend / 2, n)
    rad = length / bend
    xs, zs = rad * np.sin(ang), rad * (1 - np.cos(ang)) - rad * (1 - np.cos(bend / 2)) / 2
    taper = 1 - 0.6 * np.abs(np.linspace(-1, 1, n)) ** 2
    step = length / n
    solids = _chain(
        [(x, 0, z) for x, z in zip(xs, zs)],
        [(step * 3.0, thick * t, thick * t * 0.9) for t in taper],
        "banana",
        [rotation("y", -a) for a in ang],
    )
    tip = (xs[-1] + step * 0.9 * np.cos(ang[-1]), 0, zs[-1] + step * np.sin(ang[-1]))
    solids.append(Solid((ellipsoid(tip, (6, 3.5, 3.5), rotation("y", -ang[-1])),), "stem"))
    return solids, _radius(length / 2 + 8, thick, thick)


def cabbage(g) -> Model:
    r = _j(g, 55)
    body = ellipsoid((0, 0, 0), (r, r * _j(g, 0.95, 0.05), r * _j(g, 0.85, 0.08)))
    return [Solid((body,), "cabbage")], r


def carrot(g) -> Model:
    length, r0 = _j(g, 85), _j(g, 13)
    n = 10
    xs = np.linspace(-length / 2, length / 2, n)
    rs = r0 * np.linspace(1.0, 0.22, n)
    solids = _chain([(x, 0, 0) for x in xs], [(length / n * 0.9 + r, r, r) for r in rs], "carrot")
    solids.append(Solid((cylinder((-length / 2 - 8, 0, 0), 5, 5, 9, rotation("y", np.pi / 2)),), "leaf"))
    return solids, _radius(length / 2 + 16, r0)


def corn(g) -> Model:
    length, r = _j(g, 80), _j(g, 20)
    body = ellipsoid((0, 0, 0), (length, r, r))
    husk = ellipsoid((-length * 0.95, 0, 0), (12, 7, 7))
    return [Solid((body,), "corn"), Solid((husk,), "leaf")], _radius(length + 10, r)


def cucumber(g) -> Model:
    length, r, bend = _j(g, 75), _j(g, 17), _j(g, 0.25, 0.5)
    n = 5
    ang = np.linspace(-bend / 2, bend / 2, n)
    xs = np.linspace(-length * 0.7, length * 0.7, n)
    zs = -np.abs(xs) * np.sin(bend) * 0.3
    solids = _chain(
        [(x, 0, z) for x, z in zip(xs, zs)],
        [(length * 0.42, r, r * 0.95)] * n,
        "cucumber",
        [rotation("y", -a) for a in ang],
    )
    return solids, _radius(length * 1.1, r)


def eggplant(g) -> Model:
    big, small = _j(g, 33), _j(g, 21)
    solids = _chain([(15, 0, 0), (-25, 0, 2)], [(big * 1.15, big, big * 0.95), (small * 1.3, small, small)], "eggplant")
    solids.append(Solid((ellipsoid((-48, 0, 3), (12, 10, 10)),), "leaf"))
    return solids, _radius(60, big)


def _fruit(g, r, squash, pointy=0.0, stem: str | None = None, material="citrus") -> Model:
    rr = _j(g, r)
    solids = [Solid((ellipsoid((0, 0, 0), (rr * squash[0], rr * squash[1], rr * squash[2])),), material)]
    if pointy:
        for sign in (-1, 1):
            solids.append(
                Solid(
                    (
                        ellipsoid(
                            (sign * rr * squash[0] * 0.9, 0, 0), (rr * pointy, rr * pointy * 0.7, rr * pointy * 0.7)
                        ),
                    ),
                    material,
                )
            )
    if stem:
        solids.append(Solid((cylinder((0, 0, rr * squash[2]), 2.5, 2.5, 5),), stem))
    return solids, rr * max(squash) * 1.15


def lemon(g) -> Model:
    return _fruit(g, 30, (1.25, 0.95, 0.95), pointy=0.3)


def lime(g) -> Model:
    return _fruit(g, 24, (1.08, 1.0, 1.0), pointy=0.15)


def orange(g) -> Model:
    return _fruit(g, 38, (1.0, 1.0, 0.95), stem="stem")


def plum(g) -> Model:
    return _fruit(g, 24, (1.1, 1.0, 1.05), material="plum")


def potato(g) -> Model:
    a = _j(g, 45)
    solids = _chain(
        [(0, 0, 0), (a * 0.35, a * 0.1, 2)], [(a, a * 0.68, a * 0.55), (a * 0.6, a * 0.55, a * 0.5)], "potato"
    )
    return solids, a * 1.2


def tomato(g) -> Model:
    return _fruit(g, 32, (1.05, 1.05, 0.85), stem="leaf", material="tomato")


# ---- everyday objects (large preset) ----------------------------------------


def _flat_box(a, b, c, material, g) -> Model:
    a, b, c = _j(g, a), _j(g, b), _j(g, c)
    return [Solid((box((0, 0, 0), (a, b, c)),), material)], _radius(a, b, c)


def _can(r, h, material, g) -> Model:
    r, h = _j(g, r), _j(g, h)
    return [Solid((cylinder((0, 0, 0), r, r, h),), material)], _radius(r, h)


def _vessel(g, r, h, handle: bool, material="ceramic") -> Model:
    r, h = _j(g, r), _j(g, h)
    wall = max(2.5, r * 0.1)
    inner = cylinder((0, 0, wall), r - wall, r - wall, h)
    solids = [Solid((cylinder((0, 0, 0), r, r, h),), material, ((inner,),))]
    if handle:
        outer = box((r + 8, 0, 0), (9, 3, h * 0.6))
        hole = box((r + 8, 0, 0), (5, 4, h * 0.4))
        solids.append(Solid((outer,), material, ((hole,),)))
    return solids, _radius(r + 17, h)


MODELS: dict[str, Callable[[np.random.Generator], Model]] = {
    "arch": arch,
    "cube": cube,
    "cuboid": cuboid,
    "cylinder": cylinder_block,
    "semicylinder": semicylinder,
    "triangle": triangle,
    "banana": banana,
    "cabbage": cabbage,
    "carrot": carrot,
    "corn": corn,
    "cucumber": cucumber,
    "eggplant": eggplant,
    "lemon": lemon,
    "lime": lime,
    "orange": orange,
    "plum": plum,
    "potato": potato,
    "tomato": tomato,
    "apple": lambda g: _fruit(g, 36, (1.0, 1.0, 0.9), stem="stem", material="skin"),
    "ball": lambda g: _fruit(g, 35, (1, 1, 1), material="plastic"),
    "bell_pepper": lambda g: (
        _chain([(12, 10, 0), (-12, 10, 0), (0, -14, 0)], [(22, 22, 34)] * 3, "skin")
        + [Solid((cylinder((0, 0, 36), 4, 4, 7),), "stem")],
        50.0,
    ),
    "binder": lambda g: _flat_box(60, 48, 12, "plastic", g),
    "bowl": lambda g: (
        [
            Solid(
                (ellipsoid((0, 0, 20), (60, 60, 50)), halfspace((0, 0, 1), 20)),
                "ceramic",
                ((ellipsoid((0, 0, 20), (55, 55, 45)),),),
            )
        ],
        62.0,
    ),
    "calculator": lambda g: _flat_box(40, 70, 8, "keys", g),
    "cap": lambda g: (
        [
            Solid((ellipsoid((0, 0, 0), (45, 45, 40)), halfspace((0, 0, -1), 0)), "fabric"),
            Solid((cylinder((25, 0, 1), 45, 40, 2),), "fabric"),
        ],
        72.0,
    ),
    "cell_phone": lambda g: _flat_box(35, 70, 5, "keys", g),
    "cereal_box": lambda g: _flat_box(60, 22, 85, "paper", g),
    "coffee_mug": lambda g: _vessel(g, 40, 45, True),
    "comb": lambda g: _flat_box(80, 12, 2.5, "plastic", g),
    "dry_battery": lambda g: _can(8, 24, "label", g),
    "flashlight": lambda g: (
        [
            Solid((cylinder((0, 0, 0), 14, 14, 60, rotation("y", np.pi / 2)),), "metal"),
            Solid((cylinder((62, 0, 0), 20, 20, 12, rotation("y", np.pi / 2)),), "metal"),
        ],
        80.0,
    ),
    "food_can": lambda g: _can(38, 50, "label", g),
    "garlic": lambda g: _fruit(g, 28, (1, 1, 0.9), pointy=0.25, material="garlic"),
    "glue_stick": lambda g: _can(12, 45, "label", g),
    "keyboard": lambda g: _flat_box(110, 40, 10, "keys", g),
    "lightbulb": lambda g: (
        [
            Solid((ellipsoid((0, 0, 15), (30, 30, 35)),), "ceramic"),
            Solid((cylinder((0, 0, -30), 13, 13, 15),), "metal"),
        ],
        60.0,
    ),
    "marker": lambda g: (
        [
            Solid((cylinder((0, 0, 0), 8, 8, 60, rotation("y", np.pi / 2)),), "plastic"),
            Solid((cylinder((55, 0, 0), 9, 9, 16, rotation("y", np.pi / 2)),), "stem"),
        ],
        80.0,
    ),
    "mushroom": lambda g: (
        [
            Solid((ellipsoid((0, 0, 10), (32, 32, 22)), halfspace((0, 0, -1), -8)), "skin"),
            Solid((cylinder((0, 0, -6), 11, 11, 16),), "garlic"),
        ],
        40.0,
    ),
    "notebook": lambda g: _flat_box(65, 85, 6, "paper", g),
    "onion": lambda g: _fruit(g, 38, (1, 1, 0.95), pointy=0.18, material="onion"),
    "peach": lambda g: _fruit(g, 35, (1, 1, 1), material="skin"),
    "pear": lambda g: (
        _chain([(0, 0, -12), (0, 0, 22)], [(33, 33, 32), (20, 20, 24)], "skin")
        + [Solid((cylinder((0, 0, 48), 2.5, 2.5, 6),), "stem")],
        60.0,
    ),
    "pitcher": lambda g: _vessel(g, 50, 80, True),
    "plate": lambda g: (
        [Solid((cylinder((0, 0, 0), 90, 90, 8),), "ceramic", ((cylinder((0, 0, 8), 70, 70, 5),),))],
        92.0,
    ),
    "rubber_eraser": lambda g: _flat_box(26, 14, 8, "matte", g),
    "scissors": lambda g: (
        [
            Solid((box((30, 0, 0), (45, 5, 2), rotation("z", 0.12)),), "metal"),
            Solid((box((30, 0, 0), (45, 5, 2), rotation("z", -0.12)),), "metal"),
            Solid((cylinder((-30, 14, 0), 14, 14, 3),), "plastic", ((cylinder((-30, 14, 0), 9, 9, 4),),)),
            Solid((cylinder((-30, -14, 0), 14, 14, 3),), "plastic", ((cylinder((-30, -14, 0), 9, 9, 4),),)),
        ],
        80.0,
    ),
    "soda_can": lambda g: _can(33, 60, "label", g),
    "sponge": lambda g: _flat_box(45, 30, 18, "sponge", g),
    "stapler": lambda g: (
        [Solid((box((0, 0, -8), (70, 20, 8)),), "metal"), Solid((box((0, 0, 8), (68, 16, 8)),), "plastic")],
        75.0,
    ),
    "toothbrush": lambda g: (
        [Solid((box((0, 0, 0), (80, 7, 5)),), "plastic"), Solid((box((70, 0, 8), (14, 6, 6)),), "fabric")],
        85.0,
    ),
    "water_bottle": lambda g: (
        [Solid((cylinder((0, 0, -10), 33, 33, 75),), "plastic"), Solid((cylinder((0, 0, 75), 14, 14, 12),), "plastic")],
        95.0,
    ),
}
