"""The generic engine on a URDF of your own: springs as ``bs_pin:bushing`` elements.

A two-stage stack moving along x: a 20 kg carriage held to the ground by a spring of
k1 = 2e8 N/m, and a 5 kg slide on it held by k2 = 5e7 N/m (both very stiff in every other
direction). The two axial frequencies are checked against the textbook two-mass chain

    det(K - w^2 M) = 0,  K = [[k1 + k2, -k2], [-k2, k2]],  M = diag(m1, m2).

With ``--arm ur5`` (needs the optional example-robot-data: ``pip install bs_pin[robots]``) the
same engine analyses a UR5 arm held by a torsion spring at each joint.

    python examples/own_urdf.py [--arm ur5]
"""
from __future__ import annotations

import argparse

import numpy as np
import scipy.linalg

import bs_pin

M1, M2, K1, K2 = 20.0, 5.0, 2.0e8, 5.0e7  # [kg], [kg], [N/m], [N/m]
STIFF = 1.0e11  # [N/m] and [N*m/rad]: every direction but x is held far more stiffly


def link(name: str, mass: float, x: float) -> str:
    """A floating link: a 0.2 m cube of ``mass`` [kg] centred at (x, 0, 0) [m]."""
    i = mass * 0.2**2 / 6.0  # cube inertia about its centre [kg*m^2]
    return f"""
  <link name="{name}">
    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
      <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>
  </link>
  <joint name="{name}_float" type="floating">
    <parent link="world"/><child link="{name}"/><origin xyz="{x} 0 0"/>
  </joint>"""


def bushing(name: str, body_a: str, body_b: str, x: float, kx: float) -> str:
    """A spring joining ``body_b`` to ``body_a`` at (x, 0, 0) [m]: kx along x, STIFF elsewhere."""
    return f"""
  <bs_pin:bushing name="{name}" kind="joint" body_a="{body_a}" body_b="{body_b}">
    <bs_pin:point xyz="{x} 0 0" frame="world" unit="m"/>
    <bs_pin:stiffness translational="{kx} {STIFF} {STIFF}" translational_unit="N/m"
                      rotational="{STIFF} {STIFF} {STIFF}" rotational_unit="N*m/rad"/>
  </bs_pin:bushing>"""


URDF = f"""<?xml version="1.0"?>
<robot name="two_stage_stack" xmlns:bs_pin="https://github.com/bs-pin/bs_pin/urdf">
  <link name="world"/>{link("carriage", M1, 0.0)}{link("slide", M2, 0.3)}
  {bushing("k1", "world", "carriage", 0.0, K1)}{bushing("k2", "carriage", "slide", 0.3, K2)}
  <bs_pin:load body="slide" xyz="0.3 0 0" direction="1 0 0" frame="world" unit="m"/>
</robot>
"""


def textbook_axial_hz() -> np.ndarray:
    """The two natural frequencies [Hz] of the two-mass chain along x."""
    k = np.array([[K1 + K2, -K2], [-K2, K2]])
    return np.sqrt(scipy.linalg.eigh(k, np.diag([M1, M2]), eigvals_only=True)) / (2.0 * np.pi)


def main(argv: list[str] | None = None) -> bs_pin.Analysis:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arm", choices=("ur5", "ur10"), help="also analyse a UR arm (example-robot-data)")
    args = parser.parse_args(argv)
    result = bs_pin.analyse_urdf(URDF)
    axial = [j for j in range(len(result.frequencies_hz)) if result.mode_info(j).kind == "axial"]
    print(f"{URDF.count('<link') - 1} bodies, {len(result.labels)} coordinates")
    for j, expected in zip(axial, textbook_axial_hz()):
        print(f"  axial mode #{j + 1}: {result.frequencies_hz[j]:9.3f} Hz   (textbook {expected:9.3f} Hz)")
    print(f"  static stiffness at the slide along x: {result.static_axial_stiffness_n_per_m / 1e6:.3f} N/um "
          f"(springs in series: {1e-6 / (1 / K1 + 1 / K2):.3f} N/um)")
    if args.arm:
        from bs_pin.engines import robots  # the optional example-robot-data package

        path = robots.find_robot_urdf(f"ur_description/urdf/{args.arm}_robot.urdf")
        arm = bs_pin.analyse_urdf(robots.add_joint_bushings(path.read_text(), 1.0e5, 1.0e8))
        print(f"{args.arm}: first frequencies {np.round(arm.frequencies_hz[:4], 2)} Hz, vertical "
              f"stiffness at the tool {arm.static_axial_stiffness_n_per_m / 1e6:.3f} N/um")
    return result


if __name__ == "__main__":
    main()
