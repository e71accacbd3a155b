"""Controllers: the protocol (explicit state, batch-first) and the paper's controllers.

This package's base module holds the protocol, :class:`Measurement`, an open-loop controller and a plain steer
PD used to exercise the simulator; the SMC, fuzzy SMC and fuzzy PD / P(I+D) follow in their own modules.
"""

from stablefuzzy.controllers.base import (
    DEFAULT_SLIDING_LAMBDA,
    Controller,
    Measurement,
    OpenLoop,
    State,
    SteerPD,
)

__all__ = ["DEFAULT_SLIDING_LAMBDA", "Controller", "Measurement", "OpenLoop", "State", "SteerPD"]
