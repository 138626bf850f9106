"""What the data of a profile say about how its file was written: signs and units.

:func:`convention_warnings` checks one profile's z direction, H, psi and C
columns against what its own r, z imply (and against the scene's loads);
:func:`unit_warnings` checks patch areas and sizes for a length-unit
mistake.  Each warning names the option that would fix the file
(``--flip-z``, ``--psi-sign -1``, ``--H-sign -1``, ``--length-unit-a/-b``).
"""

import numpy

from energymin.physics.profile import angles_from_points, build_profile
from energymin.verify.profile_energy import evaluation_nodes
from energymin.verify.profile_files import node_angles

__all__ = ["convention_warnings", "unit_warnings", "z_points_inward", "bulge_height", "COS_AGREE", "UNIT_FACTOR"]

#: Cosine similarity beyond which a column is taken to agree (or, negated, to
#: have the opposite sign); between -COS_AGREE and COS_AGREE it matches neither.
COS_AGREE = 0.5
#: Length factor (nm per file unit) beyond which an area is reported as a likely unit mistake.
UNIT_FACTOR = 3.0
#: Named length units, nm per unit.
_UNITS = ((0.1, "angstrom"), (1.0e3, "um"), (1.0e6, "mm"), (1.0e7, "cm"), (1.0e9, "m"))


def _cosine(a, b):
    """sum(a b) / sqrt(sum(a^2) sum(b^2)); 0 when either is zero."""
    den = float(numpy.sqrt(numpy.sum(a * a) * numpy.sum(b * b)))
    return 0.0 if den == 0 else float(numpy.sum(a * b)) / den


def _signal(v, frac=0.05):
    """Where |v| carries signal: above ``frac`` of its largest finite value."""
    v = numpy.asarray(v, float)
    ok = numpy.isfinite(v)
    top = float(numpy.max(numpy.abs(v[ok]))) if numpy.any(ok) else 0.0
    return ok & (numpy.abs(v) > frac * top) if top > 0 else numpy.zeros(v.shape, bool)


def _drive_sign(scene):
    """+1 or -1 when every load of the scene pushes one way along z; 0 otherwise."""
    signs = []
    if scene.curvature is not None and scene.curvature.value:
        signs.append(numpy.sign(scene.curvature.value))
    for table, key in (("pressure", "value"), ("force", "value"), ("pole", "height")):
        obj = getattr(scene, table)
        if obj is not None and getattr(obj, key):
            signs.append(numpy.sign(getattr(obj, key)))
    return int(signs[0]) if signs and all(v == signs[0] for v in signs) else 0


def bulge_height(p):
    """The height of the point farthest from the edge's height, relative to it, nm."""
    dz = p.z - p.z[-1]
    return float(dz[numpy.argmax(numpy.abs(dz))])


def z_points_inward(p, scene=None, other=None):
    """Whether the data say that the z of ``p`` points into the cell, and why (or None).

    With a scene whose loads all push one way along z (curvature.value,
    pressure, force, pole height): ``p`` bulges the other way.  Without such
    a scene, against ``other`` (an energymin run folder): the two bulge to
    opposite sides of their edges.
    """
    bulge = bulge_height(p)
    scale = max(float(numpy.max(numpy.abs(p.r))), 1e-300)
    if abs(bulge) <= 1e-6 * scale:
        return None
    drive = _drive_sign(scene) if scene is not None else 0
    if drive:
        if bulge * drive < 0:
            return (f"it bulges toward {'-' if bulge < 0 else '+'}z ({bulge:+.4g} nm from its edge) while every load "
                    f"of scene {scene.name!r} pushes toward {'+' if drive > 0 else '-'}z")
        return None
    if other is not None and other.summary is not None:
        ob = bulge_height(other)
        if ob * bulge < 0 and abs(ob) > 1e-3 * abs(bulge):
            return (f"it bulges toward {'-' if bulge < 0 else '+'}z ({bulge:+.4g} nm from its edge), the energymin "
                    f"run {other.source} toward {'-' if ob < 0 else '+'}z ({ob:+.4g} nm)")
    return None


def convention_warnings(p, scene=None, label="A", other=None):
    """What the data of one profile show about its sign conventions: list of str.

    Checked on the profile as read (after any declared ``--flip-z``,
    ``--psi-sign``, ``--H-sign``), and in the frame where z points outward
    when the data say it does not (:func:`z_points_inward`: then ``--flip-z``
    is named, and the other checks are made as if it were given, so that the
    options named together are the ones that fix the file):

    - an H column against energymin's H of the polyline r, z (dual-cell
      curvatures, H > 0 for a cap toward +z): opposite sign (cosine
      similarity below -0.5 over the nodes where either is large) ->
      ``--H-sign -1``; twice energymin's (the sum of the principal
      curvatures) is reported; a column that matches neither is reported;
    - a psi column against the segment angles atan2(dz, dr) -> ``--psi-sign -1``;
    - a C column of the other sign than the scene's curvature.value on the
      coat -> ``--H-sign -1``.

    The last line names every option found together.
    """
    out, options = [], []
    who = f"{label} ({p.source})"
    inward = z_points_inward(p, scene, other)
    flip = -1.0 if inward else 1.0  # the frame of the checks below: z outward
    if inward:
        out.append(f"{who}: {inward}: its z appears to point into the cell; declare --flip-z")
        options.append("--flip-z")
    idx, rr, zz, _ = evaluation_nodes(p.r, p.z)
    used = idx >= 0
    if rr.size >= 4:
        psi_seg, lengths = angles_from_points(rr, zz)
        prof = build_profile(psi_seg, lengths)
        H_em = flip * numpy.asarray(prof.H, float)[used]
        nodes = idx[used]
        inner = numpy.zeros(nodes.size, bool)
        inner[3:-2] = True  # not the pole (a point force's ln r) nor the edge node
        after = " (with --flip-z)" if inward else ""
        if p.H is not None:
            H = p.H[nodes]
            sel = inner & (_signal(H) | _signal(H_em)) & numpy.isfinite(H)
            if numpy.count_nonzero(sel) >= 3:
                cos = _cosine(H[sel], H_em[sel])
                slope = float(numpy.sum(H[sel] * H_em[sel]) / max(numpy.sum(H_em[sel] ** 2), 1e-300))
                if cos < -COS_AGREE:
                    out.append(f"{who}: its H column has the opposite sign to energymin's H computed from its r, z"
                               f"{after} (cosine {cos:+.2f}): the file's H is +(psi' + sin psi / r)/2 or taken "
                               "with an inward normal (the lab's solve_bvp code); declare --H-sign -1 "
                               "(C is negated with it)")
                    options.append("--H-sign -1")
                elif cos > COS_AGREE and 1.7 < slope < 2.3:
                    out.append(f"{who}: its H column is {slope:.3g} x energymin's H from r, z: the sum of the "
                               "principal curvatures, not their mean (energymin: H = (c1 + c2)/2)")
                elif abs(cos) <= COS_AGREE:
                    out.append(f"{who}: its H column matches neither sign of energymin's H from r, z (cosine "
                               f"{cos:+.2f}): another definition, another length unit, or columns out of order "
                               "(--columns)")
        if "psi" in p.columns:
            psi_em = flip * node_angles(psi_seg)[used]
            psi = p.psi[nodes]
            sel = inner & (_signal(psi_em) | _signal(psi))
            if numpy.count_nonzero(sel) >= 3:
                cos = _cosine(psi[sel], psi_em[sel])
                if cos < -COS_AGREE:
                    out.append(f"{who}: its psi column has the opposite sign to the tangent angle atan2(dz, dr) of "
                               f"its r, z{after} (cosine {cos:+.2f}): psi is measured the other way; declare "
                               "--psi-sign -1")
                    options.append("--psi-sign -1")
                elif abs(cos) <= COS_AGREE:
                    out.append(f"{who}: its psi column is not the tangent angle atan2(dz, dr) of its r, z (cosine "
                               f"{cos:+.2f}), nor its negative: another angle (from the z axis?) or columns out of "
                               "order (--columns)")
    c = scene.curvature if scene is not None else None
    if p.C is not None and c is not None and c.value and "--H-sign -1" not in options:
        on = _signal(p.C, 0.5)
        if numpy.any(on) and numpy.sign(numpy.mean(p.C[on])) == -numpy.sign(c.value):
            out.append(f"{who}: its C column has the other sign than the scene's curvature.value = {c.value:g} 1/nm "
                       "on the coat: declare --H-sign -1")
            options.append("--H-sign -1")
    if len(options) > 1:
        out.append(f"{who}: together: {' '.join(options)}")
    return out


def _unit_name(k):
    for nm, name in _UNITS:
        if 0.75 < k / nm < 1.33:
            return name
    return None


def unit_warnings(pa, pb, area_a, area_b, scene=None):
    """Areas and sizes that look like a unit mistake: list of str.

    - With a scene: a patch whose area is far from ``membrane.area`` (a
      length factor k = sqrt(scene area / area) beyond 3 either way): the
      factor, the unit it matches (angstrom, um, mm, cm, m) or the length a
      non-dimensional code would be scaled by, and the ``--length-unit``
      that would apply it.  A patch of another size gives the same
      warning; its wording says both.
    - A against B: all lengths of one k times the other's (the height
      of the bulge and the square root of the area agree on k, beyond 3):
      a unit mistake, with the option that fixes it.
    """
    out = []
    if scene is not None:
        A0 = float(scene.membrane.area)
        for label, p, area in (("A", pa, area_a), ("B", pb, area_b)):
            if not area > 0:
                continue
            k = float(numpy.sqrt(A0 / area))
            if k > UNIT_FACTOR or k < 1.0 / UNIT_FACTOR:
                name = _unit_name(k)
                unit = f"lengths in {name} instead of nm" if name else (
                    f"a non-dimensional profile in units of a length of {k:.4g} nm" if k > 1 else
                    f"lengths {1 / k:.4g} x too large")
                out.append(f"{label} ({p.source}): patch area {area:.4g} nm^2 is {area / A0:.3g} x the scene's "
                           f"membrane.area {A0:.4g} nm^2: a length factor {k:.4g} ({unit}?), or a patch of another "
                           f"size; if a unit, give --length-unit-{label.lower()} {k * p.length_unit:.6g}")
    za, zb = bulge_height(pa), bulge_height(pb)
    if za != 0 and zb != 0 and area_a > 0 and area_b > 0:
        kz = abs(za / zb)
        ka = float(numpy.sqrt(area_a / area_b))
        big, small, k = ("A", "B", kz) if kz > 1 else ("B", "A", 1.0 / kz)
        p = pb if small == "B" else pa
        told = any(w.startswith(f"{small} (") for w in out)
        if not told and k > UNIT_FACTOR and abs(numpy.log(kz / ka)) < numpy.log(1.3):
            name = _unit_name(k)
            out.append(f"{small}'s lengths are {k:.4g} x smaller than {big}'s (bulge height ratio {k:.4g}, "
                       f"sqrt of the area ratio {max(ka, 1 / ka):.4g})" + (f": {name} instead of nm?" if name else
                                                                         ": a unit or a length scale?")
                       + f" give --length-unit-{small.lower()} {k * p.length_unit:.6g}")
    return out
