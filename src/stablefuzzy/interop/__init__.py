"""Bridges to other libraries, each imported lazily (``import stablefuzzy`` imports none of them).

- :mod:`stablefuzzy.interop.control` — the plant and the controllers as python-control ``nlsys`` blocks
  (optional extra ``[control]``).
"""
