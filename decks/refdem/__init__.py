"""A small pure-NumPy 2-D DEM that implements the contact law the decks configure.

It mirrors LIGGGHTS 3.8 `pair_style gran model hooke/stiffness tangential history`,
`fix wall/gran` on flat mesh walls and `fix nve/sphere` in 2-D, formula by formula
(read from the public LIGGGHTS source, written anew here), so that the two engines can be
run on the same scenes and compared.  Pieces:

- `state`      : positions, velocities, spins, radii, masses, types (immutable snapshots)
- `walls`      : wall segments and the disk-segment contact geometry
- `contact`    : the contact law, a pure function of (geometry, relative motion, history, parameters)
- `integrator` : velocity Verlet as in `fix nve/sphere`; it only sees a force function
- `model`      : assembles pairs, walls and gravity into that force function
- `scenes`     : the cross-check scenes, run by this DEM and by LIGGGHTS through the templates
"""
