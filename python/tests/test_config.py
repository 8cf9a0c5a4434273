"""td3sim.config: the effective config as `td3sim config` prints it, and the reader's errors."""

import re

import pytest
import yaml

import td3sim
from conftest import cli


class Loader(yaml.SafeLoader):
    """YAML 1.2's numbers: PyYAML's 1.1 rules read 3e-04 (no dot) as text."""


Loader.add_implicit_resolver("tag:yaml.org,2002:float",
                             re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$"),
                             list("-+0123456789."))


@pytest.mark.parametrize("args", [
    {},
    {"env": "ant", "variant": "td3_ori", "hw": "u50/td3_ori"},
    {"env": "walker2d", "set": {"hw.array.rows": 32, "td3.batch_size": 128, "seed": 7}},
])
def test_config_is_what_the_command_prints(args):
    command = ["config"]
    for key in ("env", "variant", "hw"):
        if key in args:
            command += [f"--{key}", args[key]]
    for key, value in args.get("set", {}).items():
        command += ["--set", f"{key}={value}"]
    printed = yaml.load(cli(*command).stdout, Loader=Loader)
    assert td3sim.config(**args) == printed


def test_values_keep_their_types():
    c = td3sim.config(set={"hw.clock_mhz": 150, "env.reset_noise_scale": 0.01,
                           "trace.enabled": False})
    assert c["hw"]["clock_mhz"] == 150 and isinstance(c["hw"]["clock_mhz"], int)
    assert c["env"]["reset_noise_scale"] == 0.01
    assert c["trace"]["enabled"] is False
    assert c["env"]["name"] == "hopper" and c["hw"]["flow"] == "overlapped"


def test_lists_and_a_list_of_sets():
    c = td3sim.config(set=["td3.hidden=[64, 32]"])
    assert c["td3"]["hidden"] == [64, 32]
    assert td3sim.config(set={"td3.hidden": [64, 32]}) == c


@pytest.mark.parametrize("kwargs, words", [
    ({"set": {"hw.array.rowz": 16}}, ["hw.array.rowz", "unknown key", "did you mean 'rows'"]),
    ({"set": {"hw.array.rows": "many"}}, ["hw.array.rows", "'many' is not an integer",
                                          "allowed: an integer from 1 to 4096"]),
    ({"set": {"hw.array.rows": 0}}, ["hw.array.rows", "out of range"]),
    ({"env": "hoper"}, ["env hoper", "unknown environment", "allowed: hopper"]),
    ({"variant": "td4"}, ["variant td4", "allowed:"]),
    ({"set": ["no_equals_sign"]}, ["set no_equals_sign", "expected KEY=VALUE"]),
    ({"config": "/no/such/run.yaml"}, ["/no/such/run.yaml"]),
])
def test_bad_input_is_one_line_naming_the_key(kwargs, words):
    with pytest.raises(td3sim.ConfigError) as e:
        td3sim.config(**kwargs)
    message = str(e.value)
    assert "\n" not in message
    for w in words:
        assert w in message
    assert isinstance(e.value, ValueError)


def test_a_variant_without_hw_gets_its_calibrated_design():
    assert td3sim.config(variant="td3_ori")["hw"] == td3sim.config(hw="u50/td3_ori")["hw"]
    assert td3sim.config(variant="bfp10")["hw"] == td3sim.config()["hw"]
