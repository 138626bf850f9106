"""What the Gauss-Newton preconditioner leaves out on a tether: d H / d r.

    python benchmarks/gauss_newton_radius.py [--problems tether,bud] [--nodes 100] [--accuracy 0.01,0.001]

The bending estimate 2 kappa dH^T diag(A) dH takes d H / d psi at fixed
segment lengths *and radii* (energymin.solvers.linearisation: H_i reads
the two segments beside node i), so it drops the radius dependence of
c2 = sin(psibar) / r, which a tether's tube is made of.  For each problem
this prints (a) at the ``--nodes`` solution, the eigenvalue range and
condition number of the exact Hessian (autograd) in the preconditioner's
variables, with the package's estimate and with the full d H / d psi
(autograd's Jacobian of H at fixed lengths), and (b) the solve at each
``--accuracy`` preset with either estimate, factorised densely (O(n^3):
a measurement, not a method; the structured O(n) factor does not yet hold
the radius part).
"""

import argparse

import numpy
from autograd import hessian, jacobian
from scipy.linalg import cho_factor, cholesky, solve_triangular

from energymin.physics.profile import Profile
from energymin.scene import accuracy
from energymin.solvers import precondition
from energymin.solvers.equilibrium import solve
from energymin.verify.reference_problems import PROBLEMS


def estimate_with_radius(problem, x):
    """The package's Gauss-Newton estimate with the bending part's d H / d psi in full, (n, n)."""
    p = problem.profile(x)
    lengths = numpy.asarray(p.lengths)
    J = jacobian(lambda psi: Profile(psi, lengths).H)(x)
    parts = problem.hessian_estimates(x)
    M = sum(parts.values()) - parts["bending"] + 2.0 * problem.kappa * (J.T * numpy.asarray(p.cell_area)) @ J
    return 0.5 * (M + M.T)


def conditioning(H, M):
    L = cholesky(M + 1e-10 * numpy.diag(numpy.diag(M)), lower=True)
    S = solve_triangular(L, solve_triangular(L, H, lower=True).T, lower=True)
    ev = numpy.linalg.eigvalsh(0.5 * (S + S.T))
    return ev.min(), ev.max(), ev.max() / ev.min()


def _dense_with_radius(problem, x):
    M = estimate_with_radius(problem, x) / problem.kappa
    return cho_factor(M + 1e-10 * numpy.diag(numpy.maximum(numpy.diag(M), 1e-300)), lower=True)[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    ap.add_argument("--problems", default="tether,bud")
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--accuracy", default="0.01,0.001")
    args = ap.parse_args(argv)
    print("| problem | nodes | estimate | eigenvalues of the preconditioned Hessian | condition number |")
    print("|---|---|---|---|---|")
    for name in args.problems.split(","):
        eq = solve(PROBLEMS[name].scene(args.nodes))
        x = numpy.asarray(eq.x, float)
        H = hessian(eq.problem.energy)(x)
        for label, M in (("package", precondition.gauss_newton(eq.problem, x)),
                         ("with d H / d r", estimate_with_radius(eq.problem, x))):
            lo, hi, cond = conditioning(H, M)
            print(f"| {name} | {args.nodes} | {label} | {lo:.3g} to {hi:.3g} | {cond:.3g} |", flush=True)
    print()
    print("| problem | preset | estimate | converged | iterations | evaluations |")
    print("|---|---|---|---|---|---|")
    dense, start = precondition._dense_gauss_newton, precondition.FACTOR_FROM
    for name in args.problems.split(","):
        for target in (float(a) for a in args.accuracy.split(",")):
            scene = accuracy.apply(PROBLEMS[name].scene(200), target)
            for label in ("package", "with d H / d r"):
                if label != "package":
                    precondition._dense_gauss_newton, precondition.FACTOR_FROM = _dense_with_radius, 10**9
                try:
                    eq = solve(scene)
                finally:
                    precondition._dense_gauss_newton, precondition.FACTOR_FROM = dense, start
                print(f"| {name} | {target:g} | {label} | {eq.converged} | {eq.iterations} | {eq.evaluations} |",
                      flush=True)


if __name__ == "__main__":
    main()
