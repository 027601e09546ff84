"""activeaero.Config: built from defaults, a TOML file, a nested dict or dotted keys, checked by
the CLI's descriptors. The reference for every value and message is the CLI on the same input."""
import pickle

import pytest

import activeaero
from conftest import run_cli


def test_defaults_are_the_readme_table():
    cfg = activeaero.Config()
    # README "Parameters (defaults = the report's table)".
    assert cfg["vehicle.speed_m_per_s"] == 40.0
    assert cfg["suspension.spring_N_per_m"] == 80000.0
    assert cfg["aero.model"] == "seed"
    assert cfg["controller.prefilter"] == "auto"
    assert cfg["solver.max_steps"] == 500000
    assert cfg["actuator.hard_stops"] is False
    assert cfg["solver.atol_per_state"] == {}
    assert repr(cfg) == "Config()"


def test_dotted_kwargs_nested_dict_and_sections_agree():
    a = activeaero.Config(**{"vehicle.speed_m_per_s": 45, "aero.model": "stall"})
    b = activeaero.Config({"vehicle": {"speed_m_per_s": 45.0}, "aero": {"model": "stall"}})
    c = activeaero.Config(vehicle={"speed_m_per_s": 45}, aero={"model": "stall"})
    d = activeaero.Config()
    d.set("vehicle.speed_m_per_s", 45)
    d["aero.model"] = "stall"
    assert a == b == c == d
    assert a["vehicle.speed_m_per_s"] == 45.0 and isinstance(a["vehicle.speed_m_per_s"], float)
    assert a != activeaero.Config()
    assert repr(a) == "Config({'vehicle.speed_m_per_s': 45.0, 'aero.model': 'stall'})"


def test_to_toml_is_config_show_and_round_trips(tmp_path):
    cfg = activeaero.Config(**{"vehicle.speed_m_per_s": 45, "controller.prefilter": 2.5,
                               "solver.atol_per_state": {"alpha_rad": 1e-12}, "actuator.hard_stops": True})
    shown = run_cli("config", "show", "--set", "vehicle.speed_m_per_s=45", "--set", "controller.prefilter=2.5",
                    "--set", "solver.atol_per_state.alpha_rad=1e-12", "--set", "actuator.hard_stops=true").stdout
    assert cfg.to_toml() == shown.rstrip("\n") + "\n" or cfg.to_toml() == shown
    assert activeaero.Config.from_toml(cfg.to_toml()) == cfg
    path = tmp_path / "my.toml"
    path.write_text(cfg.to_toml())
    assert activeaero.Config(path) == cfg
    assert activeaero.Config(str(path), **{"vehicle.speed_m_per_s": 30})["vehicle.speed_m_per_s"] == 30.0
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    assert cfg.to_dict()["vehicle"]["speed_m_per_s"] == 45.0


def test_toml_file_of_the_repository(source_dir):
    cfg = activeaero.Config(f"{source_dir}/configs/high-fidelity.toml")
    shown = run_cli("config", "show", "-c", f"{source_dir}/configs/high-fidelity.toml").stdout
    assert cfg.to_toml().strip() == shown.strip()


def test_atol_per_state_entries():
    cfg = activeaero.Config()
    cfg.set("solver.atol_per_state.alpha_rad", 1e-12)
    cfg.set("solver.atol_per_state.compression_m", 1e-11)
    assert cfg["solver.atol_per_state"] == {"alpha_rad": 1e-12, "compression_m": 1e-11}


def cli_error(*assignment):
    """The CLI's message for `--set KEY=VALUE`, without its "activeaero: configuration error: --set " prefix."""
    args = []
    for a in assignment:
        args += ["--set", a]
    err = run_cli("config", "show", *args, expect=2).stderr.strip()
    prefix = "activeaero: configuration error: --set "
    assert err.startswith(prefix), err
    return err[len(prefix):]


@pytest.mark.parametrize("key,value,text", [
    ("vehicle.speed_m_per_s", -1, "-1"),
    ("aero.trim_angle_rad", 2.0, "2.0"),
    ("aero.model", "wing", '"wing"'),
    ("actuator.restitution", 1.5, "1.5"),
    ("scenario.t_end_s", float("nan"), "nan"),
    ("solver.max_steps", 0, "0"),
])
def test_bad_value_raises_value_error_like_the_cli(key, value, text):
    with pytest.raises(ValueError) as error:
        activeaero.Config(**{key: value})
    message = str(error.value)
    assert key in message
    assert isinstance(error.value, activeaero.ConfigError)
    assert message == cli_error(f"{key}={text}")


def test_range_is_named():
    with pytest.raises(ValueError, match=r"^vehicle\.speed_m_per_s = -1: must be > 0 m/s$"):
        activeaero.Config().set("vehicle.speed_m_per_s", -1)
    with pytest.raises(ValueError, match=r"^aero\.model = \"wing\": unknown value; allowed: seed, seed-ar, flat-plate, stall"):
        activeaero.Config().set("aero.model", "wing")


def test_unknown_key_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown key 'vehicle\.sped_m_per_s' \(known keys in \[vehicle\]: "
                                         r"speed_m_per_s, corner_mass_kg"):
        activeaero.Config(**{"vehicle.sped_m_per_s": 45})
    with pytest.raises(ValueError, match=r"unknown key 'wing\.span' \(known sections: vehicle, aero"):
        activeaero.Config({"wing": {"span": 1}})


@pytest.mark.parametrize("key,value,expected", [
    ("vehicle.speed_m_per_s", "fast", 'vehicle.speed_m_per_s = "fast": expected a number'),
    ("vehicle.speed_m_per_s", True, "vehicle.speed_m_per_s = true: expected a number"),
    ("solver.max_steps", 1.5, "solver.max_steps = 1.5: expected an integer"),
    ("actuator.hard_stops", 1, "actuator.hard_stops = 1: expected true or false"),
    ("aero.model", 3, "aero.model = 3: expected a string"),
    ("controller.prefilter", "manual", 'controller.prefilter = "manual": expected a number or "auto"'),
])
def test_wrong_type(key, value, expected):
    with pytest.raises(ValueError) as error:
        activeaero.Config().set(key, value)
    assert str(error.value) == expected


def test_checks_across_keys_when_made_and_when_used():
    with pytest.raises(ValueError, match=r"scenario\.output_step_s = 5 s is longer than scenario\.t_end_s = 3 s"):
        activeaero.Config(**{"scenario.output_step_s": 5})
    cfg = activeaero.Config()
    cfg.set("scenario.output_step_s", 5)  # one key at a time may pass through a bad combination ...
    with pytest.raises(ValueError, match="longer than"):
        activeaero.simulate(cfg)       # ... but nothing runs with it
    with pytest.raises(ValueError, match="longer than"):
        cfg.validate()


def test_bad_toml_file_names_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[vehicle]\nspeed_m_per_s = -3.0\n")
    with pytest.raises(ValueError, match=r"bad\.toml:2: vehicle\.speed_m_per_s = -3: must be > 0 m/s"):
        activeaero.Config(path)
    with pytest.raises(ValueError, match="cannot read config file"):
        activeaero.Config(tmp_path / "missing.toml")
