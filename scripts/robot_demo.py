"""A UR arm from example-robot-data held by a torsion spring per joint, through the bs_pin engine.

Prints the first natural frequencies [Hz] and the static stiffness at the tool (unit force
downwards at ``tool0``) from the Pinocchio path, and how far Pinocchio's M, K, load and
frequencies are from the Pinocchio-free reference (yourdfpy finite differences).

    python scripts/robot_demo.py [--arm ur5|ur10] [--k-rot N*m/rad] [--k-trans N/m] [--modes N]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import scipy.linalg

from bs_pin.solvers import analysis
from bs_pin.engines import robots
from bs_pin.errors import BsPinError

ARMS = {"ur5": "ur_description/urdf/ur5_robot.urdf", "ur10": "ur_description/urdf/ur10_robot.urdf"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arm", choices=sorted(ARMS), default="ur5")
    parser.add_argument("--k-rot", type=float, default=1.0e5, help="joint torsion stiffness [N*m/rad]")
    parser.add_argument("--k-trans", type=float, default=1.0e8, help="joint translational stiffness [N/m]")
    parser.add_argument("--modes", type=int, default=6, help="how many frequencies to print")
    args = parser.parse_args(argv)
    try:
        urdf = robots.add_joint_bushings(robots.find_robot_urdf(ARMS[args.arm]).read_text(),
                                         args.k_rot, args.k_trans)
        reference = robots.reference_system(urdf)
        system = analysis.multibody_system(urdf).permuted_to(reference.labels)
        result = analysis.analyse_system(system)
    except BsPinError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    reference_hz = np.sqrt(scipy.linalg.eigh(reference.stiffness, reference.mass,
                                             eigvals_only=True)) / (2 * np.pi)
    print(f"{args.arm}: {len(system.labels)} revolute joints, a bushing on each "
          f"(k_rot {args.k_rot:g} N*m/rad, k_trans {args.k_trans:g} N/m), zero configuration")
    for j, f in enumerate(result.modes.frequencies_hz[:args.modes]):
        print(f"  mode {j + 1}: {f:9.3f} Hz   (reference {reference_hz[j]:9.3f} Hz)")
    print(f"  static stiffness at tool0, vertical: {result.static_axial_stiffness_n_per_m:.6g} N/m")
    print("Pinocchio vs yourdfpy finite differences, max |difference| / max |value|:")
    for name, a, b in (("M", system.mass, reference.mass), ("K", system.stiffness, reference.stiffness),
                       ("load", system.load, reference.load),
                       ("frequencies", result.modes.frequencies_hz, reference_hz)):
        print(f"  {name:12s} {np.abs(a - b).max() / np.abs(b).max():.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
