"""Cost of the profile's self-intersection and self-contact tests against node count.

    python benchmarks/self_contact_scaling.py [--repeats 5] [--all-pairs]

Times physics.profile.self_intersections and self_contact on a bud-like profile (a
sphere's cap, a cone, a flat patch; half the nodes on the cap) at 100-5000 nodes:
medians of --repeats calls, and the fitted exponent of time against n. With
--all-pairs it also times the O(n^2) all-pairs tests they replaced (tests/test_self_contact.py).
"""

import argparse
import statistics
import sys
from pathlib import Path

import numpy

from energymin.physics.profile import self_contact, self_intersections
from energymin.verify.timing import time_calls

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def bud(n):
    half = n // 2
    t = numpy.linspace(0, 0.9 * numpy.pi, half)
    h = 10 + 60 * (1 - numpy.cos(0.9 * numpy.pi))
    r = numpy.concatenate([60 * numpy.sin(t), numpy.linspace(30, 3000, n + 1 - half)])
    z = numpy.concatenate([h - 60 * (1 - numpy.cos(t)), numpy.zeros(n + 1 - half)])
    return r, z


def median_time(f, repeats):
    """Median wall time of ``repeats`` calls of ``f()``, s (verify.timing.time_calls)."""
    return statistics.median(time_calls(f, repeats)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--all-pairs", action="store_true")
    args = ap.parse_args(argv)
    if args.all_pairs:
        from test_self_contact import all_pairs_contact, all_pairs_intersections
    sizes = [100, 200, 500, 1000, 2000, 5000]
    rows = []
    print("| nodes | self_intersections (ms) | self_contact (ms) |" + (" all pairs: intersections, contact (ms) |" if args.all_pairs else ""))
    print("|---|---|---|" + ("---|" if args.all_pairs else ""))
    for n in sizes:
        r, z = bud(n)
        ti = median_time(lambda: self_intersections(r, z), args.repeats)
        tc = median_time(lambda: self_contact(r, z, 1.0), args.repeats)
        line = f"| {n} | {1e3 * ti:.2f} | {1e3 * tc:.2f} |"
        if args.all_pairs:
            ai = median_time(lambda: all_pairs_intersections(r, z), max(1, args.repeats // 2))
            ac = median_time(lambda: all_pairs_contact(r, z, 1.0), max(1, args.repeats // 2))
            line += f" {1e3 * ai:.1f}, {1e3 * ac:.1f} |"
        rows.append((n, ti, tc))
        print(line, flush=True)
    n, ti, tc = (numpy.array(c) for c in zip(*rows))
    big = n >= 500
    print(f"fitted exponent (n >= 500): self_intersections {numpy.polyfit(numpy.log(n[big]), numpy.log(ti[big]), 1)[0]:.2f}, "
          f"self_contact {numpy.polyfit(numpy.log(n[big]), numpy.log(tc[big]), 1)[0]:.2f}")


if __name__ == "__main__":
    main()
