"""Controller configuration: defaults from the robot parameters, file, --set, clear errors."""
import pytest

from bench import params
from bench.controller.config import ConfigError, default_config, load_config


def test_defaults_come_from_the_robot_parameters():
    config = load_config()
    robot = params.load()
    assert dict(config.plant) == robot.values("plant") and dict(config.esc) == robot.values("esc")
    assert config.sensor_timeout_s == 0.5 and config.status_rate_hz == 10.0 and config.node_id == 10
    assert config.bus is None
    assert set(config.gains()) == {"depth", "roll", "pitch", "yaw"}
    assert default_config().axes == config.axes


def test_file_and_overrides(tmp_path):
    path = tmp_path / "ctl.toml"
    path.write_text(
        '[controller]\nbus = "virtual:ctl"\nnode_id = 11\n'
        "[controller.depth]\nomega_b = 1.8\nzeta = 0.7\nreference_omega = 2.0\n"
        "[controller.estimator]\nangular_accel_cutoff_hz = 8.0\n"
        "[controller.model]\nZ_wdot = 5.0\n"
    )
    config = load_config(path, ["depth.zeta=0.6", "yaw.acceleration_feedback=false", "controller.status_rate_hz=20"])
    assert config.bus == "virtual:ctl" and config.node_id == 11 and config.status_rate_hz == 20.0
    assert (config.axes["depth"].omega_b, config.axes["depth"].zeta,
            config.axes["depth"].reference_omega) == (1.8, 0.6, 2.0)
    assert config.axes["yaw"].acceleration_feedback is False
    assert config.estimator.angular_accel_cutoff_hz == 8.0
    assert config.plant["Z_wdot"] == 5.0 and config.gains()["depth"].K_m == 5.0     # the controller's belief


def test_parameter_file_option(tmp_path):
    text = params.default_path().read_text().replace('Z_wdot   = { value = 7.8,', 'Z_wdot   = { value = 9.5,')
    path = tmp_path / "robot.toml"
    path.write_text(text)
    assert load_config(overrides=[f"parameters='{path}'"]).plant["Z_wdot"] == 9.5


@pytest.mark.parametrize(
    "content, match",
    [
        ("[controller.depth]\nzeta = 'high'\n",
         r"ctl\.toml: \[controller\.depth\]\.zeta: expected a number > 0 \(1\), got 'high'"),
        ("[controller.depth]\nzeta = -1\n", r"ctl\.toml: \[controller\.depth\]\.zeta: expected a number > 0"),
        ("[controller]\nnode_id = 200\n", r"ctl\.toml: \[controller\]\.node_id: expected an integer >= 1 <= 127"),
        ("[controller]\ntimeout = 1\n", r"ctl\.toml: \[controller\]\.timeout: expected one of the keys .*node_id.* "
                                        r"\(unknown key\)"),
        ("[controller.model]\nmass = 3\n", r"\[controller\.model\]\.mass: expected one of the \[plant\] parameters "
                                          r".*\(unknown robot parameter\)"),
        ("[controller.estimator]\nlinear_accel_cutoff_hz = -5.0\n",
         r"\[controller\.estimator\]\.linear_accel_cutoff_hz: expected a number > 0 or none \(Hz\), got -5\.0"),
        ("[controller]\nparameters = 3\n", r"\[controller\]\.parameters: expected a string or none, got 3"),
        ("[controller.roll]\nomega_b = 0.5\n", r"ctl\.toml: \[controller\] roll: omega_b=0\.5 .*K_p"),
        ("[controller]\ndepth = 3\n", r"depth: expected a table"),
        ("[controller\n", r"ctl\.toml: cannot read"),
        ("[controller.depth]\nacceleration_feedback = 'yes'\n", r"acceleration_feedback: expected true or false"),
    ],
)
def test_bad_file_names_file_key_and_expectation(tmp_path, content, match):
    path = tmp_path / "ctl.toml"
    path.write_text(content)
    with pytest.raises(ConfigError, match=match):
        load_config(path)


def test_bad_override_names_the_option():
    with pytest.raises(ConfigError,
                       match=r"--set depth\.zeta=abc: \[controller\.depth\]\.zeta: expected a number > 0"):
        load_config(overrides=["depth.zeta=abc"])
    with pytest.raises(ConfigError, match=r"--set roll\.omega_b=0\.1: .*roll: omega_b=0\.1"):
        load_config(overrides=["roll.omega_b=0.1"])
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        load_config(overrides=["depth.zeta"])


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="no such controller configuration file"):
        load_config(tmp_path / "absent.toml")
