"""Where Monte Carlo chunks are computed: in this process, or as tasks on a Dask cluster.

An edge layer like :mod:`umpc_cli.artifacts`: it may import ``core``, ``artifacts`` and
``errors``; ``cli`` imports it. :mod:`.chunks` holds the one chunk loop every command uses
(:func:`~.chunks.run_chunks`) and the in-process executor; :mod:`.tasks` the pure chunk
functions; :mod:`.cluster` the Dask executor, the only module that imports ``distributed``
(and only when ``--workers`` or ``--scheduler`` is given).
"""
