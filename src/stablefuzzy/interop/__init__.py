"""Bridges to other libraries, each imported lazily (``import stablefuzzy`` imports none of them).

- :mod:`stablefuzzy.interop.control` — the plant and the controllers as python-control ``nlsys`` blocks
  (optional extra ``[control]``);
- :mod:`stablefuzzy.interop.distributed` — distributed execution of studies' chunks on Dask (optional extra
  ``[dask]``).
"""
