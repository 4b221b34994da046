"""Four-bar linkage (crank, coupler, rocker), rigid or with elastic links."""
from __future__ import annotations

import math

import numpy as np

from ..drives import ConstantSpeed
from ..spec import ElasticLink, Mechanism, RevoluteJoint, RigidBody


def freudenstein_output(theta, a, b, c, d, branch: int = 1):
    """Rocker angle ψ(θ) [rad] of a four-bar (ground pivots at (0,0) and (d,0); crank a, coupler b,
    rocker c) by the closed-form (Freudenstein) solution; branch ±1 picks the assembly."""
    k1, k2, k3 = d / a, d / c, (a**2 - b**2 + c**2 + d**2) / (2 * a * c)
    A = np.cos(theta) - k1 - k2 * np.cos(theta) + k3
    B = -2 * np.sin(theta)
    C = k1 - (k2 + 1) * np.cos(theta) + k3
    disc = B**2 - 4 * A * C
    return 2 * np.arctan2(-B - branch * np.sqrt(disc), 2 * A)


def four_bar(*, crank: float = 0.1, coupler: float = 0.35, rocker: float = 0.3,
             ground: float = 0.3, crank_speed: float = 20.0, theta0: float = 0.3,
             elastic_coupler: bool = False, elastic_crank: bool = False,
             elastic_rocker: bool = False, E: float = 7e10, density: float = 2700.0,
             width: float = 0.01, height: float = 0.01, elements: int | dict = 4,
             masses: tuple[float, float, float] = (0.2, 0.5, 0.4), gravity: float = 0.0,
             branch: int = 1, diameter: float | None = None,
             name: str = "four_bar") -> Mechanism:
    """A four-bar: crank pinned to ground at the origin and driven at `crank_speed` from
    `theta0`; coupler pinned to the crank tip; rocker pinned to ground at (ground, 0); the
    coupler tip and rocker tip joined by a loop-closing revolute "loop". Rigid links are bars
    of mass `masses[i]` (uniform-bar inertia); elastic links have a rectangular section
    width × height of material (E, density), or a solid circular section of `diameter`;
    `elements` is one count for every elastic link or a {link: count} dict. The initial
    configuration is the rigid closed-form assembly (branch ±1); `flexlink.analyses.assembly`
    refines it.
    """
    lengths = {"crank": crank, "coupler": coupler, "rocker": rocker}
    elastic = {"crank": elastic_crank, "coupler": elastic_coupler, "rocker": elastic_rocker}
    area, inertia = width * height, width * height**3 / 12
    m = Mechanism(name, gravity=(0.0, -gravity))
    for (link, L), mass in zip(lengths.items(), masses):
        n_el = elements.get(link, 4) if isinstance(elements, dict) else elements
        if elastic[link] and diameter is not None:
            m.add(ElasticLink(name=link, length=L, elements=n_el, E=E, density=density,
                              diameter=diameter, reference="chord"))
        elif elastic[link]:
            m.add(ElasticLink(name=link, length=L, elements=n_el, E=E, density=density,
                              A=area, I=inertia, fibre_distance=height / 2,
                              reference="chord"))
        else:
            m.add(RigidBody(name=link, mass=mass, inertia=mass * L**2 / 12, com=(L / 2, 0.0),
                            points={"tip": (L, 0.0)}))
    psi = float(freudenstein_output(theta0, crank, coupler, rocker, ground, branch))
    ax, ay = crank * math.cos(theta0), crank * math.sin(theta0)
    bx, by = ground + rocker * math.cos(psi), rocker * math.sin(psi)
    phi = math.atan2(by - ay, bx - ax)
    # velocities of the rigid linkage at theta0 (solve the velocity loop equations)
    jac = np.array([[-coupler * math.sin(phi), rocker * math.sin(psi)],
                    [coupler * math.cos(phi), -rocker * math.cos(psi)]])
    rhs = -crank_speed * np.array([-crank * math.sin(theta0), crank * math.cos(theta0)])
    phid, psid = np.linalg.solve(jac, rhs)
    m.add(RevoluteJoint(name="crank_joint", parent="ground", child="crank",
                        drive=ConstantSpeed(crank_speed, theta0)))
    m.add(RevoluteJoint(name="coupler_joint", parent="crank", child="coupler", parent_at="tip",
                        angle=phi - theta0, speed=phid - crank_speed))
    m.add(RevoluteJoint(name="rocker_joint", parent="ground", child="rocker",
                        parent_at=(ground, 0.0), angle=psi, speed=psid))
    m.add(RevoluteJoint(name="loop", parent="coupler", child="rocker", parent_at="tip",
                        child_at="tip", cut=True))
    return m


def crank_rocker(*, crank_speed: float = 120.0, coupler_elements: int = 8,
                 rocker_elements: int = 6, diameter: float = 0.008, E: float = 2.0e11,
                 density: float = 7850.0, theta0: float = 0.0) -> Mechanism:
    """The crank-rocker four-bar of the design-study benchmarks: ground 0.30 m, a rigid
    (massless) crank 0.08 m driven at `crank_speed` [rad/s] from `theta0`, and steel rods of
    `diameter` (solid circular) as coupler 0.28 m and rocker 0.20 m, meshed with 8 and 6
    elements (chord reference frames). Grashof: the crank turns fully."""
    return four_bar(crank=0.08, coupler=0.28, rocker=0.20, ground=0.30,
                    crank_speed=crank_speed, theta0=theta0, elastic_coupler=True,
                    elastic_rocker=True, E=E, density=density, diameter=diameter,
                    elements={"coupler": coupler_elements, "rocker": rocker_elements},
                    masses=(0.0, 0.0, 0.0), name="crank_rocker")
