"""Stability and the stability atlas (``docs/stability.md``, ``docs/distributed.md``).

- :mod:`.lumped_model`: the lumped-mass model, its air and its ``lambda_max``
- :mod:`.friction`: the friction between neighbouring links
- :mod:`.sweep`: the parallel sweep of the cube that makes an atlas
- :mod:`.atlas`: the atlas and its queries
- :mod:`.variables`: what an atlas holds, with units and descriptions
- :mod:`.storage`: the atlas's files
- :mod:`.distributed`: the sweep in chunks on a Dask cluster
"""
