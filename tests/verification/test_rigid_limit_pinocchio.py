"""The rigid limit against an independent code: the turret-and-two-tubes arm of
test_spatial_links (every joint driven by a quintic move) in formulation = "rigid" gives the
drive torques of Pinocchio's RNEA on a URDF that carries the beams' masses (each tube a line
mass ρA·L with the twist's rotary inertia ρ(Iy + Iz)·L about its axis: exactly the mass the
Euler–Bernoulli beam carries, which has no section rotary inertia in bending), and its elastic
links made 1e4× stiffer give the same torques to 2e-4 of each torque's peak (slow)."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements.sections import tube

pin = pytest.importorskip("pinocchio")

from test_spatial_links import G0, _flexible_arm  # noqa: E402  (the same arm)

TUBE = tube(0.05, 0.004)
RHO = 2700.0
ENDS = {"j1": 1.0, "j2": -0.6, "j3": 0.9}


def _inertial(mass, com, I):
    ixx, iyy, izz = np.diag(I)
    return (f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>'
            "</inertial>")


def _beam(length):
    m = RHO * TUBE.A * length
    axial = RHO * (TUBE.Iy + TUBE.Iz) * length
    return _inertial(m, (length / 2, 0, 0), np.diag([axial, m * length**2 / 12,
                                                     m * length**2 / 12]))


def arm_urdf() -> str:
    """The arm as URDF: base (3 kg), the tubes as line masses, the payload on a fixed joint."""
    links = {"base": _inertial(3.0, (0, 0, 0.05), np.diag([0.02, 0.02, 0.03])),
             "upper": _beam(0.6), "fore": _beam(0.5),
             "payload": _inertial(2.0, (0.05, 0, 0), np.eye(3) * 2e-3)}
    joints = [("j1", "revolute", "world", "base", (0, 0, 0), (0, 0, 1)),
              ("j2", "revolute", "base", "upper", (0, 0, 0.1), (0, 1, 0)),
              ("j3", "revolute", "upper", "fore", (0.6, 0, 0), (0, 1, 0)),
              ("grip", "fixed", "fore", "payload", (0.5, 0, 0), None)]
    xml = ['<robot name="arm"><link name="world"/>']
    xml += [f'<link name="{n}">{body}</link>' for n, body in links.items()]
    for name, kind, parent, child, at, axis in joints:
        ax = "" if axis is None else f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>'
        lim = '<limit lower="-6" upper="6" effort="1e3" velocity="10"/>' if axis else ""
        xml.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child '
                   f'link="{child}"/><origin xyz="{at[0]} {at[1]} {at[2]}"/>{ax}{lim}</joint>')
    return "".join(xml) + "</robot>"


def pinocchio_torques(t):
    """RNEA drive torques (n_t, 3) of the URDF arm along the quintic moves."""
    model = pin.buildModelFromXML(arm_urdf())
    model.gravity.linear = np.array([0.0, 0.0, -G0])
    data = model.createData()
    laws = [fl.Quintic(end=ENDS[j], duration=0.6) for j in ("j1", "j2", "j3")]
    out = []
    for tk in t:
        q, v, a = (np.array([float(x) for x in col]) for col in zip(*(law(tk) for law in laws)))
        out.append(np.array(pin.rnea(model, data, q, v, a)))
    return np.array(out)


def _torques(sol):
    return np.stack([np.asarray(sol.drive_force(j)) for j in ("j1", "j2", "j3")], 1)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_the_rigid_formulation_gives_pinocchios_torques():
    sol = fl.simulate(_flexible_arm(formulation="rigid"), 0.6, 2e-3)
    R, P = _torques(sol), pinocchio_torques(np.asarray(sol.t))
    peak = np.abs(P).max(axis=0)
    assert np.all(peak > 1.0)                     # every joint carries a real load
    assert np.all(np.abs(R - P).max(axis=0) < 1e-9 * peak), np.abs(R - P).max(axis=0) / peak


@pytest.mark.slow
def test_stiffened_elastic_links_give_pinocchios_torques():
    ig = fl.GeneralizedAlpha(rho_inf=0.0)
    sol = fl.simulate(_flexible_arm(stiff=1e4), 0.6, 2e-3, initial="static", integrator=ig)
    r, P = _torques(sol), pinocchio_torques(np.asarray(sol.t))
    peak = np.abs(P).max(axis=0)
    assert np.all(np.abs(r - P).max(axis=0) < 2e-4 * peak), np.abs(r - P).max(axis=0) / peak
    late = np.asarray(sol.t) >= 0.2
    assert np.all(np.abs(r - P)[late].max(axis=0) < 1e-5 * peak)
