"""Output folders and file formats, meshes of the revolved surface, figures.

One idea per module, each importing only those above it in this list:

* :mod:`~energymin.output.names` - the file names and table columns of an output folder
  (imports nothing);
* :mod:`~energymin.output.formats` - JSON and CSV, exact to the bit;
* :mod:`~energymin.output.folders` - which paths may be written or replaced, the lock, the
  marker and the atomic writer (:class:`~energymin.output.folders.OutputError`);
* :mod:`~energymin.output.provenance` - which scene an output was made from;
* :mod:`~energymin.output.runs` - reading a run folder back;
* :mod:`~energymin.output.mesh` - the revolved surface and its area and volume;
* :mod:`~energymin.output.mesh_files` - its PLY, GLB and VTK files;
* :mod:`~energymin.output.run_writer` - writing a run folder (static and kinetics);
* :mod:`~energymin.output.checkpoint` - a kinetics run's checkpoint and work folder;
* :mod:`~energymin.output.plot` - figures (PNG).
"""
