"""Settings that reach a requested accuracy: ``energymin run --accuracy 0.01``.

:data:`PRESETS` maps a relative error to the node count and solver
tolerance that reached it on every reference problem of ``energymin bench``
(tether radius and force, small force with and without linkers, pressure
bleb with linkers, coat bud; docs/accuracy.md has the measurements, the
command that made them and the times):

* 1% (``0.01``): 100 nodes, ``solver.gtol`` 1e-4. Worst measured error
  -0.44% (the coat bud's energy; -0.41% since the coat edge has its own
  share of the nodes, docs/accuracy.md); the bud at 50 nodes was -1.06%.
* 0.1% (``0.001``): 400 nodes, ``solver.gtol`` 1e-6. Worst +0.086% (the
  tether force, whose 0.08% floor is the fixed-area patch's bent-edge
  correction, docs/model.md); at 200 nodes the bud's energy was -0.12%.
* 0.01% (``0.0001``): 1200 nodes, ``solver.gtol`` 1e-7. Worst -0.0049%
  (the confined force's pole height; the bud -0.0042%, the tether force
  +0.0033%, under the seed's edge condition, which has no finite-patch floor
  on the tether). 800 nodes reached only -0.009% on the bud and the
  confined force (no margin), and 1200 nodes at gtol 1e-6 left the bleb at
  +0.009%; gtol 1e-8 was no more accurate at 1200 nodes and took more
  iterations; above 1200 unknowns the dense preconditioner gives way to the
  diagonal one and the tether took 2100-3600 iterations. Not met near a
  pinch-off: the coat bud at C = 0.016 1/nm (neck 1.4 nm) of
  docs/cross-validation.md is 1.3e-4 from its solve_bvp reference.

The 1% preset solves the coarse-to-fine stages before the last to
``solver.stage_gtol`` 1e-2 (measured: half the iterations on the bud and
the bleb, a third fewer on the tether, the worst error -0.414%).  The
finer presets solve every stage to their gtol: at 0.1% the bleb's linker
fixed point took 15 iterations instead of 2 after loose stages and the
solve was slower (0.468 s against 0.267 s), and at 0.01% a loose stage left
the bleb at 1200 nodes +0.042% from its reference (docs/accuracy.md,
"Coarse stages").

A target between two presets gets the finer one. Finer than 0.01% is not
offered; set ``mesh.nodes`` and ``solver.gtol`` yourself (the bench tables
show what they give).
"""

from energymin.scene.changes import with_changes

__all__ = ["PRESETS", "settings_for", "apply"]

#: Relative error -> dotted scene changes, measured (docs/accuracy.md).
PRESETS = {
    0.01: {"mesh.nodes": 100, "solver.gtol": 1e-4, "solver.stage_gtol": 1e-2},
    0.001: {"mesh.nodes": 400, "solver.gtol": 1e-6},
    0.0001: {"mesh.nodes": 1200, "solver.gtol": 1e-7},
}


def settings_for(target):
    """The dotted scene changes for a relative error ``target``.

    Parameters
    ----------
    target : float
        Wanted relative error, in [0.0001, 1).

    Returns
    -------
    dict
        ``{"mesh.nodes": N, "solver.gtol": g}`` (and ``"solver.stage_gtol"``
        where the preset loosens the stages) of the loosest preset at least as
        accurate as ``target``.

    Raises
    ------
    ValueError
        Outside [0.0001, 1), with the allowed range in the message.
    """
    target = float(target)
    finest = min(PRESETS)
    if not (finest <= target < 1.0):
        raise ValueError(
            f"--accuracy must be a relative error in [{finest:g}, 1) (measured presets: "
            f"{', '.join(f'{k:g}' for k in sorted(PRESETS, reverse=True))}); got {target:g}"
        )
    key = max(k for k in PRESETS if k <= target)
    return dict(PRESETS[key])


def apply(scene, target):
    """The scene with the node count and tolerance of :func:`settings_for`."""
    return with_changes(scene, settings_for(target))
