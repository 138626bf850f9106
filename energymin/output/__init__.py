"""Output folders and file formats, meshes of the revolved surface, figures."""
