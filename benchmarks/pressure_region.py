"""Pressure on the inner area only (``[pressure] area``): minimiser against the BVP.

On a coat bud with the pressure on the coat (kappa 90 kBT, lambda0 0.001
pN/nm, patch 4e6 nm^2, C = 0.010 1/nm on 50265 nm^2, p = 1e-5 pN/nm^2 on
the same 50265 nm^2), for each node count: the minimiser (solver.gtol
1e-9) against one BVP solution (tol 1e-8, from the 800-node minimiser):
relative pole-height, distance/z_max and energy errors and the observed
order between successive node counts.  Then the same at the lab's edge
condition (``edge="paper"``) against the lab's own area-parametrised normal
force balance (tests/test_pressure.py), the slab-closure potential alone
(no ring force), the coat alone, and the pressure on the whole patch.

    nice -n 10 python benchmarks/pressure_region.py [--nodes 100,200,400,800]

docs/model.md ("Pressure on part of the membrane") quotes its output.
"""

import argparse
import datetime
import subprocess
import sys
from pathlib import Path

import numpy

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from energymin.verify.bvp import _Model, solve_scene  # noqa: E402
from energymin.verify.distance import max_normal_distance  # noqa: E402
from energymin.solvers.equilibrium import solve  # noqa: E402
from energymin.scene import with_changes  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_pressure import _coat_bud, _lab_normal_balance  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", default="100,200,400,800")
    args = ap.parse_args(argv)
    nodes = [int(v) for v in args.nodes.split(",")]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"# {' '.join(sys.argv)}; {datetime.datetime.utcnow():%Y-%m-%d %H:%M} UTC; commit {commit}")
    fine = solve(_coat_bud(max(nodes)))
    ref = solve_scene(fine.scene, eq=fine, tol=1e-8)
    print(f"BVP: converged {ref.converged}, mesh {ref.mesh_nodes}, pole {ref.pole_height:.6f} nm, "
          f"energy {ref.energy['total']:.6f} pN nm (pressure {ref.energy['pressure']:.6f}), "
          f"max |Ham| {ref.hamiltonian:.1e}")
    print("| nodes | converged | L-BFGS iterations | pole height (nm) | pole rel. err | order | "
          "dist / z_max | order | energy rel. err | order |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    prev = prev_n = None
    for n in nodes:
        eq = fine if n == max(nodes) else solve(_coat_bud(n))
        err = (abs(eq.pole_height / ref.pole_height - 1),
               max_normal_distance(eq.profile.r, eq.profile.z, ref.r, ref.z) / ref.z_max,
               abs(eq.energy["total"] / ref.energy["total"] - 1))
        orders = [""] * 3 if prev is None else [f"{numpy.log(p / e) / numpy.log(n / prev_n):.2f}"
                                                for p, e in zip(prev, err)]
        print(f"| {n} | {eq.converged} | {eq.iterations} | {eq.pole_height:.6f} | {err[0]:.2e} | {orders[0]} | "
              f"{err[1]:.2e} | {orders[1]} | {err[2]:.2e} | {orders[2]} |")
        prev, prev_n = err, n
    paper = solve_scene(fine.scene, eq=fine, tol=1e-8, edge="paper")
    lab, ours = _lab_normal_balance(paper)
    print(f"edge paper: energymin bvp pole {paper.pole_height:.6f} nm; at the pole offset ours {ours:.6f}, "
          f"the lab's normal balance {lab:.6f} (rel {lab / ours - 1:+.2e})")
    none = with_changes(fine.scene, {"pressure.value": 0.0})
    p0 = solve_scene(none, eq=fine, tol=1e-8, edge="paper")
    lab0, ours0 = _lab_normal_balance(p0)
    print(f"edge paper, p = 0: ours {ours0:.6f}, the lab's {lab0:.6f} (rel {lab0 / ours0 - 1:+.2e})")
    keep = _Model.pressure_parts

    def slab_only(self, y):
        r, psi, a = y[0], y[2], y[3]
        sig, d1, _ = self.p_step(a)
        p, sp, cp = self.p, numpy.sin(psi), numpy.cos(psi)
        return (p * sig * numpy.pi * r * r * sp, 2 * numpy.pi * p * sig * r * sp, 0.0 * r,
                p * sig * numpy.pi * r * r * cp, p * d1 * numpy.pi * r * r * sp)

    _Model.pressure_parts = slab_only
    lid = solve_scene(fine.scene, eq=fine, tol=1e-8)
    _Model.pressure_parts = keep
    print(f"slab closure alone (lid at the coat edge, no ring force): pole {lid.pole_height:.6f} nm")
    coat = solve_scene(with_changes(fine.scene, {"pressure": None}), eq=fine, tol=1e-8)
    print(f"coat alone (no pressure): pole {coat.pole_height:.6f} nm")
    whole = with_changes(fine.scene, {"pressure.area": None})
    w = solve(whole)
    print(f"the same p on the whole patch: minimiser pole {w.pole_height:.6f} nm (converged {w.converged})")
    # pressure.area = membrane.area against no pressure.area (the scene of tests/test_pressure.py)
    base = with_changes(_coat_bud(100, p=2.0e-6, gtol=1e-6), {"pressure.area": None})
    region = with_changes(base, {"pressure.area": base.membrane.area})
    a, b = solve(base), solve(region)
    ra, rb = solve_scene(base, eq=a), solve_scene(region, eq=a)
    print(f"pressure.area = membrane.area (p = 2e-6, 100 nodes): minimiser pole {b.pole_height!r} against "
          f"{a.pole_height!r} (rel {b.pole_height / a.pole_height - 1:.1e}), energies rel "
          + ", ".join(f"{k} {b.energy[k] / a.energy[k] - 1:.1e}" for k in a.energy)
          + f"; BVP pole rel {rb.pole_height / ra.pole_height - 1:.1e}, pressure energy rel "
          f"{rb.energy['pressure'] / ra.energy['pressure'] - 1:.1e}")


if __name__ == "__main__":
    main()
