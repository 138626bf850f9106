"""The extremes suite: does every scene at and beyond the seed's parameter
ranges either converge or stop with a specific reason?

Each :class:`Case` is a static scene. :func:`run_case` solves it and
classifies the outcome (:func:`classify`):

* ``"converged"``: the minimiser met its tolerance, every number is finite,
  the energy recomputed independently from the written profile
  (:func:`energymin.verify.profile_energy.discrete_energy`, which rebuilds the geometry
  from the node coordinates) equals the reported one, the scaled gradient
  is below ``solver.gtol``, and the profile does not cross itself;
* ``"stopped"``: the solve did not converge, or converged to a profile that
  crosses itself, and its message says why (the reservoir exhausted by a
  force past the tether barrier, an overlapping membrane, the iteration
  limit...);
* ``"rejected"``: the scene was refused before solving (a SceneError);
* ``"FAIL"``: anything else, a defect: a NaN, an exception, a converged
  result whose energy or gradient does not check out, a stop without a
  reason.

:data:`GRID` is the whole grid (``energymin.verify.extremes.cases()``), over and
beyond the seed's ranges: kappa 10-150 kBT, lambda0 1e-4 to 0.1 pN/nm,
k_lin 0.01-0.5 pN/nm, zeta 1e-3 to 1, force 0.01-30 pN, pressure 1e-6 to
1e-3 pN/nm^2, C up to 0.05 1/nm, 20 to 2000 nodes. :data:`FAST` is the
subset the test suite runs. ``python -m energymin.verify.extremes [--fast]
[--set KEY=VALUE ...] [--markdown FILE]`` runs them and prints the table of
docs/accuracy.md under a header (the command, the machine, the load, the git
commit, the settings). ``--set solver.method=newton`` (repeatable; the parser
of :mod:`energymin.verify.overrides`, as the benchmarks' ``--set``) applies a
setting to every scene of the grid.
"""

import argparse
import itertools
import math
import os
import shlex
import sys
import time
from dataclasses import dataclass, field

import numpy

from energymin.scene import SceneError, scene_from_dict
from energymin.scene import with_changes
from energymin.solvers.equilibrium import solve
from energymin.verify.overrides import parse_overrides
from energymin.verify.profile_energy import discrete_energy
from energymin.verify.timing import format_header, machine_facts

__all__ = ["Case", "cases", "GRID", "FAST", "classify", "run_case", "run_grid", "format_table"]

#: The membrane every case starts from (the seed's defaults).
BASE_MEMBRANE = {"kappa_kBT": 90.0, "tension": 0.001, "area": 4.0e7}
#: Nodes of a case unless it varies them.
BASE_NODES = 100
#: The coat area of the seed's figures, nm^2.
COAT_AREA = 50265.0
#: Relative agreement required between the reported energy and the energy
#: recomputed from the written profile (scale: the sum of |terms|).
ENERGY_RTOL = 1e-8


@dataclass(frozen=True)
class Case:
    """One scene of the suite.

    Attributes
    ----------
    name : str
        Short label, e.g. ``"force F=30 lambda=0.001"``.
    family : str
        What is varied (force, linkers, pressure, coat, pole, nodes).
    tables : dict
        Scene tables besides the base membrane (which ``membrane`` entries
        here update) and mesh.
    nodes : int
    """

    name: str
    family: str
    tables: dict = field(default_factory=dict)
    nodes: int = BASE_NODES

    def scene_dict(self):
        tables = {k: dict(v) for k, v in self.tables.items()}
        membrane = dict(BASE_MEMBRANE)
        membrane.update(tables.pop("membrane", {}))
        if "kappa" in membrane:
            membrane.pop("kappa_kBT")
        d = {"name": self.name.replace(" ", "_"), "membrane": membrane, "mesh": {"nodes": self.nodes}}
        d.update(tables)
        return d

    def scene(self, overrides=None):
        """The validated scene, with the dotted ``overrides`` (``{"solver.method": "newton"}``) applied."""
        scene = scene_from_dict(self.scene_dict(), source=f"energymin.verify.extremes: {self.name}")
        return with_changes(scene, dict(overrides)) if overrides else scene


def _fmt(v):
    return f"{v:g}"


def cases(full=True):
    """The cases of the suite: the whole grid, or (``full=False``) the fast subset."""
    out = []
    if not full:
        return list(FAST)
    for F, lam in itertools.product((0.01, 1.0, 10.0, 30.0), (1e-4, 1e-3, 0.1)):
        out.append(Case(f"force F={_fmt(F)} lambda={_fmt(lam)}", "force",
                        {"membrane": {"tension": lam}, "force": {"value": F}}))
    for F, k in itertools.product((1.0, 10.0), (10.0, 150.0)):
        out.append(Case(f"force F={_fmt(F)} kappa={_fmt(k)}kBT", "force",
                        {"membrane": {"kappa_kBT": k}, "force": {"value": F}}))
    for F, k_lin, zeta in itertools.product((1.0, 10.0, 30.0), (0.01, 0.5), (1e-3, 1.0)):
        out.append(Case(f"force F={_fmt(F)} k_lin={_fmt(k_lin)} zeta={_fmt(zeta)}", "linkers",
                        {"force": {"value": F}, "linkers": {"stiffness": k_lin, "zeta": zeta}}))
    for p, lk in itertools.product((1e-6, 1e-4, 1e-3), (None, (0.01, 1.0), (0.5, 1e-3))):
        tables = {"pressure": {"value": p}}
        label = f"pressure p={_fmt(p)}"
        if lk is not None:
            tables["linkers"] = {"stiffness": lk[0], "zeta": lk[1]}
            label += f" k_lin={_fmt(lk[0])} zeta={_fmt(lk[1])}"
        out.append(Case(label, "pressure", tables))
    for C, k, lam in itertools.product((0.005, 0.016, 0.03, 0.05), (10.0, 150.0), (1e-4, 0.1)):
        out.append(Case(f"coat C={_fmt(C)} kappa={_fmt(k)}kBT lambda={_fmt(lam)}", "coat",
                        {"membrane": {"kappa_kBT": k, "tension": lam},
                         "curvature": {"value": C, "area": COAT_AREA}}))
    for h, lam in itertools.product((10.0, 3000.0, 20000.0), (1e-3, 0.1)):
        out.append(Case(f"pole h={_fmt(h)} lambda={_fmt(lam)}", "pole",
                        {"membrane": {"tension": lam}, "pole": {"height": h}}))
    for n in (20, 2000):
        out.append(Case(f"tether nodes={n}", "nodes",
                        {"membrane": {"kappa": 370.26, "tension": 0.01}, "pole": {"height": 3000.0}}, n))
        out.append(Case(f"bud nodes={n}", "nodes", {"curvature": {"value": 0.013, "area": COAT_AREA}}, n))
    return out


#: The fast subset run by the test suite: one case per way of failing or
#: succeeding at an extreme, at few nodes.
FAST = (
    Case("force F=30 lambda=0.001", "force", {"force": {"value": 30.0}}, 40),
    Case("force F=0.01 lambda=0.1", "force", {"membrane": {"tension": 0.1}, "force": {"value": 0.01}}, 40),
    Case("force F=30 k_lin=0.5 zeta=0.001", "linkers",
         {"force": {"value": 30.0}, "linkers": {"stiffness": 0.5, "zeta": 1e-3}}, 40),
    Case("pressure p=0.001", "pressure", {"pressure": {"value": 1e-3}}, 40),
    Case("pressure p=1e-06 k_lin=0.01 zeta=1", "pressure",
         {"pressure": {"value": 1e-6}, "linkers": {"stiffness": 0.01, "zeta": 1.0}}, 40),
    Case("coat C=0.05 kappa=10kBT lambda=0.0001", "coat",
         {"membrane": {"kappa_kBT": 10.0, "tension": 1e-4}, "curvature": {"value": 0.05, "area": COAT_AREA}}, 40),
    Case("coat C=0.03 kappa=150kBT lambda=0.1", "coat",
         {"membrane": {"kappa_kBT": 150.0, "tension": 0.1}, "curvature": {"value": 0.03, "area": COAT_AREA}}),
    Case("tether nodes=20", "nodes",
         {"membrane": {"kappa": 370.26, "tension": 0.01}, "pole": {"height": 3000.0}}, 20),
)

GRID = tuple(cases(full=True))


def _finite(eq):
    arrays = [eq.profile.r, eq.profile.z, eq.profile.H, eq.x]
    if eq.phi is not None:
        arrays.append(eq.phi)
    values = [v for v in eq.energy.values()] + [eq.scaled_gradient]
    return all(numpy.all(numpy.isfinite(numpy.asarray(a, float))) for a in arrays) and all(
        math.isfinite(v) for v in values
    )


def classify(eq):
    """The verdict on one equilibrium: (status, reason, checks).

    Returns
    -------
    status : {"converged", "stopped", "FAIL"}
    reason : str
        Why it stopped, or what failed; "" when converged.
    checks : dict
        ``finite``, ``crosses_itself``, ``energy_rel_error`` (reported
        against recomputed, or None when not finite), ``scaled_gradient``.
    """

    checks = {"finite": _finite(eq), "crosses_itself": None, "energy_rel_error": None,
              "scaled_gradient": float(eq.scaled_gradient)}
    if not checks["finite"]:
        return "FAIL", "non-finite numbers in the result", checks
    checks["crosses_itself"] = eq.crosses_itself
    checks["admissible"] = bool(numpy.all(eq.profile.r[1:] > 0.0))
    parts = discrete_energy(eq.scene, eq.profile.r, eq.profile.z, phi=eq.phi, C=eq.C)
    scale = sum(abs(v) for k, v in eq.energy.items() if k != "total") or 1.0
    checks["energy_rel_error"] = abs(parts["total"] - eq.energy["total"]) / scale
    if eq.converged and not checks["crosses_itself"]:
        if not checks["admissible"]:
            return "FAIL", "converged to a profile that crosses the axis (r < 0)", checks
        if checks["energy_rel_error"] > ENERGY_RTOL:
            return "FAIL", f"energy does not check: relative error {checks['energy_rel_error']:.3g}", checks
        if eq.scaled_gradient > eq.scene.solver.gtol:
            return "FAIL", f"converged with scaled gradient {eq.scaled_gradient:.3g} > gtol", checks
        return "converged", "", checks
    if checks["crosses_itself"] and "crosses itself" not in eq.message:
        return "FAIL", "crosses itself without saying so", checks
    reason = _short_reason(eq)
    if not reason:
        return "FAIL", "stopped without a reason", checks
    return "stopped", reason, checks


def _short_reason(eq):
    """The stop message without a "converged" verdict (scipy's reason kept)."""
    parts = [p.strip() for p in eq.message.split(";")]
    keep = [p for p in parts if p and not p.startswith("converged")]
    return "; ".join(keep)


def run_case(case, overrides=None):
    """Solve one case (with the dotted solver ``overrides``, if any) and classify it: a dict row of the table."""

    row = {"name": case.name, "family": case.family, "nodes": case.nodes}
    try:
        scene = case.scene(overrides)
    except SceneError as exc:
        row.update(status="rejected", reason=str(exc), wall_time_s=0.0, iterations=0)
        return row
    t0 = time.perf_counter()
    try:
        eq = solve(scene)
    except Exception as exc:  # a defect, reported as such
        row.update(status="FAIL", reason=f"{type(exc).__name__}: {exc}", wall_time_s=time.perf_counter() - t0,
                   iterations=None)
        return row
    wall = time.perf_counter() - t0
    status, reason, checks = classify(eq)
    row.update(
        status=status,
        reason=reason,
        wall_time_s=wall,
        iterations=int(eq.iterations),
        hessians=int(eq.hessians),
        energy=float(eq.energy["total"]),
        pole_height=float(eq.pole_height),
        z_max=float(eq.z_max),
        overhang=bool(eq.overhang),
        neck_radius=eq.neck_radius,
        edge_fraction=float(eq.edge_fraction),
        **checks,
    )
    return row


def run_grid(case_list=None, progress=None, overrides=None):
    """Run cases (default: the whole grid) one after another, each with ``overrides``; list of rows."""
    rows = []
    for case in (GRID if case_list is None else case_list):
        row = run_case(case, overrides)
        rows.append(row)
        if progress is not None:
            progress(f"{row['status']:9s} {row['wall_time_s']:6.1f} s  {case.name}  {row['reason'][:120]}")
    return rows


def format_table(rows):
    """Markdown table of the rows, plus a count per status."""
    head = ["case", "nodes", "status", "time (s)", "iterations", "pole height (nm)", "edge r / R",
            "energy check", "reason"]
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        e = r.get("energy_rel_error")
        out.append("| " + " | ".join([
            r["name"], str(r["nodes"]), r["status"], f"{r['wall_time_s']:.1f}",
            str(r.get("iterations")),
            f"{r['pole_height']:.4g}" if "pole_height" in r else "",
            f"{r['edge_fraction']:.2f}" if "edge_fraction" in r else "",
            "" if e is None else f"{e:.1e}",
            r["reason"].replace("|", "/"),
        ]) + " |")
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    out.append("")
    out.append("Counts: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m energymin.verify.extremes", description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="only the fast subset")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a solver setting for every scene of the grid, e.g. solver.method=newton (repeatable)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args(argv)
    try:
        overrides = parse_overrides(args.set)
    except ValueError as exc:
        ap.error(str(exc))
    facts = machine_facts()
    facts["solver overrides (--set)"] = ", ".join(f"{k}={v}" for k, v in overrides.items()) or "none"
    given = sys.argv[1:] if argv is None else argv
    command = " ".join(["python -m energymin.verify.extremes"] + [shlex.quote(a) for a in given])
    t0 = time.perf_counter()
    rows = run_grid(cases(full=not args.fast), progress=lambda m: print(m, file=sys.stderr, flush=True),
                    overrides=overrides)
    facts["whole run (s)"] = f"{time.perf_counter() - t0:.0f}"
    facts["load average (1, 5, 15 min) at end"] = "%.2f, %.2f, %.2f" % os.getloadavg()
    text = format_header(facts, command) + "\n" + format_table(rows)
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as fh:
            fh.write(text + "\n")
    return 1 if any(r["status"] == "FAIL" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
