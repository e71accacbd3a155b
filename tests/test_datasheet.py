"""The certified steer-loop datasheet (issue 27 item 4): the lag fit against closed forms, the contract against
the full plant (friction on, which the certificate leaves out) at the vertices of the certified box."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.datasheet import fit_lag, steer_datasheet
from stablefuzzy.errors import ParameterError
from stablefuzzy.references import default_reference

UNC = sf.ParameterUncertainty.load()
BOX = ("vehicle.steer_inertia", "steer_motor.efficiency", "steer_motor.torque_constant", "steer_motor.resistance",
       "vehicle.cs2", "vehicle.steer_friction_rolling")


@pytest.mark.parametrize(("tau", "delay_samples"), [(0.05, 0), (0.12, 3), (0.0, 2)])
def test_the_fit_recovers_a_lag_and_a_delay(tau: float, delay_samples: int) -> None:
    """A ramp-hold-return command through e^{−ds}/(τs + 1), written in closed form: the fit gives τ and d back."""
    t = np.arange(0.0, 6.0 + 1e-9, 0.01)
    d = 0.01 * delay_samples
    u = np.interp(t, [0.0, 1.0, 2.0, 3.0, 4.0, 6.0], [0.0, 0.0, 0.2, 0.2, 0.0, 0.0])

    def lagged_ramp(tt: np.ndarray) -> np.ndarray:
        """1/(τs+1) applied to the piecewise-linear u: the sum of the lag's responses to its slope changes."""
        out = np.zeros_like(tt)
        for t0, slope in ((1.0, 0.2), (2.0, -0.2), (3.0, -0.2), (4.0, 0.2)):
            r = np.clip(tt - t0, 0.0, None)
            out += slope * (r - (tau * (1.0 - np.exp(-r / tau)) if tau > 0 else 0.0))
        return out

    fitted_tau, fitted_delay, rms = fit_lag(t, u, lagged_ramp(t - d))
    assert fitted_delay == pytest.approx(d, abs=1e-12)
    assert fitted_tau == pytest.approx(tau, abs=2e-5)  # the bounded search's tolerance (1e-6) and lsim's ramp
    assert rms < 1e-5


NO_FRICTION = {"vehicle.steer_friction_rolling": 0.0, "vehicle.steer_friction_standstill": 0.0}


@pytest.mark.parametrize(("name", "friction"), [
    ("smc", False), ("fsmc", False), ("fsmc", True),
    pytest.param("smc", True, marks=pytest.mark.xfail(strict=True, reason=(
        "issue 21 item 1: friction is not in Theorem S; S1 on the whole box proves the SMC with a tighter band "
        "(0.112 rad/s), and with the box's highest friction |γ − γ_d| exceeds the contract's ε it gives")))])
def test_the_contract_holds_on_the_full_plant_at_the_box_vertices(name: str, friction: bool, suite,
                                                                   sampled) -> None:
    """The S1 (smc) and S2 (fsmc) datasheets: on the paper's trapezoid, at the vertices of the certified box — with
    the friction the certificate leaves out switched off (what is proven), and with the box's rolling friction at
    both ends (what runs) — and the plant's own couplings, max |γ − γ_d| after the settling time (1 s for S2's
    limsup) stays within ε, and |γ − G∗γ_d| within ε_G."""
    sheet = steer_datasheet(name, suite.controllers[name], sampled[name], envelope=suite.spec.envelope,
                            plant=UNC.nominal)
    assert sheet.epsilon > sheet.band_e > 0 and sheet.epsilon_lag >= sheet.epsilon
    assert sheet.reference_rate_max == suite.spec.envelope.reference_rate_max
    if friction:
        plants = UNC.vertices(BOX)
    else:
        box = UNC.vertices(BOX[:-1])
        plants = sf.PlantBatch.from_params([box.member(i).with_values(NO_FRICTION) for i in range(len(box))])
    res = sf.simulate(plants, suite.controllers[name], default_reference(), t_final=12.0, record="full")
    t, gamma, gamma_d = res.t, res.states[:, :, 1], res.reference.position[0, :, 1]
    after = t >= max(1.0, sheet.settle_time or 0.0)
    worst = float(np.max(np.abs(gamma - gamma_d)[:, after]))
    assert worst <= sheet.epsilon, (worst, sheet.epsilon)
    from stablefuzzy.datasheet import _lag  # the same G the datasheet states

    shift = round(sheet.delay / (t[1] - t[0]))
    g_ref = _lag(t, np.concatenate([np.full(shift, gamma_d[0]), gamma_d[: gamma_d.size - shift]]),
                 sheet.time_constant)
    assert float(np.max(np.abs(gamma - g_ref)[:, after])) <= sheet.epsilon_lag
    assert "friction" in " ".join(sheet.assumptions)  # what it leaves out is said
    assert math.isclose(sheet.between, sheet.period * (suite.spec.envelope.steer_rate_max
                                                       - suite.spec.envelope.reference_rate_max))


def test_no_contract_without_a_certificate(suite, sampled) -> None:
    import dataclasses

    from stablefuzzy.stability import Verdict

    failed = dataclasses.replace(sampled["smc"], verdict=Verdict.UNDECIDED)
    with pytest.raises(ParameterError, match="undecided"):
        steer_datasheet("smc", suite.controllers["smc"], failed, envelope=suite.spec.envelope, plant=UNC.nominal)
