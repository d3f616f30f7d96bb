"""Radial meshes of the localization sphere shipped with femhotspot (meshio ``.msh``).

Installed as ``femhotspot.meshes``; a file name given as ``hotspot.mesh`` that is not
a path to an existing file is looked up here, so ``mesh="sphere_graded_100.msh"``
works in a wheel install and from any working directory.
"""
