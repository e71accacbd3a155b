"""Controllers: the protocol (explicit state, batch-first), the laws of the paper and the composed steer controller.

- :mod:`.base` — the :class:`Controller` protocol, :class:`Measurement`, an open-loop and a plain PD controller;
- :mod:`.laws` — the static laws: SMC switching term (eq. (9)), fuzzy SMC (eq. (10)-(11)), fuzzy PD (eq. (13)),
  and the :class:`SteerLaw` protocol every consumer reads; :mod:`.wiring` — which inputs a law is fed;
- :mod:`.gains` — K₁, K₂ of the SMC from the uncertainty bounds (eq. (8));
- :mod:`.steer` — :class:`SteerController`, the one sampled-data steer controller wiring any law;
- :mod:`.actuation` — the servo's inverse and the drive speed loop; :mod:`.pid` — the PI/PD/PID baselines.
"""

from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse
from stablefuzzy.controllers.base import (
    DEFAULT_SLIDING_LAMBDA,
    Controller,
    Measurement,
    OpenLoop,
    State,
    SteerPD,
)
from stablefuzzy.controllers.gains import OperatingEnvelope, SMCGains, smc_gains
from stablefuzzy.controllers.laws import (
    ClosedFormLaw,
    FuzzyLaw,
    FuzzyPDLaw,
    FuzzySMCLaw,
    SteerLaw,
    SwitchingLaw,
    three_input_law,
)
from stablefuzzy.controllers.pid import SteerPID, tune_pid
from stablefuzzy.controllers.steer import SteerController, SteerState
from stablefuzzy.controllers.wiring import PD, PI_D, PID3, SURFACE, Input, Wiring

__all__ = [
    "DEFAULT_SLIDING_LAMBDA",
    "PD",
    "PID3",
    "PI_D",
    "SURFACE",
    "ClosedFormLaw",
    "Controller",
    "FuzzyLaw",
    "FuzzyPDLaw",
    "FuzzySMCLaw",
    "Input",
    "Measurement",
    "OpenLoop",
    "OperatingEnvelope",
    "SMCGains",
    "SpeedLoop",
    "State",
    "SteerController",
    "SteerLaw",
    "SteerMotorInverse",
    "SteerPD",
    "SteerPID",
    "SteerState",
    "SwitchingLaw",
    "Wiring",
    "smc_gains",
    "three_input_law",
    "tune_pid",
]
