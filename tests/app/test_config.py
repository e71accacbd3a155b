"""Configuration: the commented default parses to the defaults; bad input names the key and the value."""

import tomllib

import pytest

from stablefuzzy.app.config import DEFAULT_CONFIG_TOML, Config, load_config
from stablefuzzy.errors import ConfigError


def test_default_toml_is_the_default_config(tmp_path):
    parsed = Config.model_validate(tomllib.loads(DEFAULT_CONFIG_TOML))
    assert parsed == Config()
    path = tmp_path / "cfg.toml"
    path.write_text(DEFAULT_CONFIG_TOML)
    cfg = load_config(path)
    assert cfg.design_spec().lambda_ == 5.0 and cfg.scenario.holds == [(3.0, 7.0), (9.0, 12.0)]
    assert cfg.scenario.ramps_end == [3.0, 9.0]


def test_perturbed_plant_applies_factors_and_values():
    cfg = Config()
    nom, per = cfg.nominal_plant(), cfg.perturbed_plant()
    assert per.vehicle.steer_inertia == pytest.approx(1.5 * nom.vehicle.steer_inertia, rel=1e-15)
    assert per.vehicle.mass == pytest.approx(1.3 * nom.vehicle.mass, rel=1e-15)
    assert per.vehicle.steer_friction_rolling == 40.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[scenario]\nspeeed = 1.0\n", r"unknown key 'scenario.speeed'"),
        ("[scenario]\nt_final = -3.0\n", r"scenario.t_final = -3.0"),
        ("[scenario]\nt_final = 'long'\n", r"scenario.t_final = 'long'"),
        ("[design]\nn_terms = 8\n", r"design.n_terms = 8.*odd"),
        ('[plant]\noverrides = { "vehicle.wings" = 2.0 }\n', r"unknown parameter 'vehicle.wings'"),
        ('[plant]\noverrides = { "vehicle.steer_inertia" = -5.0 }\n', r"steer_inertia"),
        ("[scenario\n", r"TOML syntax error"),
        (
            "[controllers.fsmc]\noutput_centres = [0.5, 0.4, 1.0]\ninput_scale = 1.0\noutput_scale = 90.0\n",
            r"output_centres",
        ),
    ],
)
def test_bad_config_names_key_and_value(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_missing_file():
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_config("/nonexistent/cfg.toml")


def test_defaults_are_the_core_dataclasses_defaults() -> None:
    """One source for each default: the configuration's defaults build exactly the core's default objects."""
    import dataclasses

    from stablefuzzy.controllers.gains import OperatingEnvelope
    from stablefuzzy.references import Trapezoid
    from stablefuzzy.suite import DesignSpec

    cfg = Config()
    assert cfg.design_spec() == DesignSpec()
    assert cfg.design_spec().envelope == OperatingEnvelope()
    assert cfg.scenario.reference().steer == Trapezoid()
    # and every field of the schema that names a field of the dataclass has its default (no literal re-typed)
    spec = {f.name: f.default for f in dataclasses.fields(DesignSpec)}
    for name, field in type(cfg.design).model_fields.items():
        if name in spec and name != "envelope":
            assert field.default == spec[name], name


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[scenario]\nt_final = 12.005\n",
         r"scenario.t_final = 12.005 s must be a multiple of scenario.control_period"),
        ("[scenario]\nplant_dt = 0.003\n", r"scenario.plant_dt = 0.003 s must divide scenario.control_period = 0.01"),
        ("[scenario]\nt_final = 200000.0\n", r"200000000 plant steps exceeds 10000000"),
        ("[claims]\nspacings = [1.0, 1.5, 2.0]\n", r"claims.spacings needs at least 6 distinct values"),
        ("[claims]\nplants = 20\n[claims.design_grid]\nplants = 30\n",
         r"claims.design_grid.plants = 30: .* at most claims.plants = 20"),
        ("[claims.design_grid]\nmargins = [0.05, 0.05]\n", r"claims.design_grid.margins = \[0.05, 0.05\]: .*distinct"),
        ("[claims.design_grid]\nfirst_targets = [0.0]\n", r"first_targets"),
        ("[design]\nfirst_target = 1.5\n", r"design.first_target = 1.5"),
    ],
)
def test_scenario_arithmetic_and_sweeps_are_checked_at_load(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message and "{" not in message  # one line, no dict repr of the table


def test_override_outside_the_box_says_how_to_widen_it(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[plant]\noverrides = { "vehicle.steer_friction_rolling" = 40.0 }\n')
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    # the packaged box of the rolling steer friction is [10.5, 22.5] N·m (docs/controllers.md, gains table)
    assert "= 40 lies outside the uncertainty box [10.5, 22.5]" in message
    assert "widen [uncertainty.vehicle.steer_friction_rolling]" in message and "np.float64" not in message
