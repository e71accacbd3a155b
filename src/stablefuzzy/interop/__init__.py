"""Bridges to other libraries, each imported lazily: distributed execution of studies (:mod:`.distributed`)."""
