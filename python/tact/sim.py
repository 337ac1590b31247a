"""The simulation parts of tact: the MuJoCo closed loop of ``tact simulate``, the studies of ``tact
study`` and ``tact campaign``, the task set-ups and the scenario plans (also at the top level:
``tact.simulate`` is ``tact.sim.simulate``).

They live in the simulation extension ``_tact_sim`` (the ``tact-sim`` wheel), which links MuJoCo's
native library from the ``mujoco`` package: ``pip install 'tact[sim]'`` installs both. Without them
this module's import raises an ImportError that says what to install; the control parts (``tact.Robot``,
``tact.learn``, ``tact.Superposition``, ``tact.Prioritized``) work without MuJoCo.
"""

import tact as _tact

if not _tact.SIMULATION:
    raise ImportError(f"tact.sim needs MuJoCo: {_tact._SIM_MISSING}; {_tact.INSTALL_SIM}", name="tact.sim")

globals().update({name: getattr(_tact._native, name) for name in _tact._SIMULATION})

__all__ = list(_tact._SIMULATION)
