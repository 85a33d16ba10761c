"""Scale-out on Ray: sweeps over seeds and config overrides, sharded evaluation.

Ray is an optional extra (``pip install 'crowdplan[ray]'``) and is imported only
when a command needs it. The task bodies in :mod:`crowdplan.distributed.tasks`
are plain functions over run folders, so the same code runs one after another in
this process (``--serial``), on local Ray workers, or on a cluster.
"""
