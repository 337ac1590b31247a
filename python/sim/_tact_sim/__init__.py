"""The native module of tact's simulation parts (``_tact_sim._tact_sim``); use it through ``tact`` and
``tact.sim``, which load it when it is installed (``pip install 'tact[sim]'``)."""
