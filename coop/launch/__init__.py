"""Running an experiment: in one process (:mod:`~coop.launch.inproc`), or as processes over Zenoh
(:mod:`~coop.launch.launcher`), and what ``coop run`` shows meanwhile.
"""
