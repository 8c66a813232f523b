"""The scenario schema (issue #7): every part validates itself, every bad key, type or value
is refused at load with one line naming the dotted field, and DumpScenario round-trips."""

import pytest

from drake_mmimit.errors import ScenarioError
from drake_mmimit.scenario import DumpScenario, LoadScenario, Scenario


@pytest.mark.parametrize(
    "text, field",
    [
        # Moved here from tests/systems/test_station.py (issue #2's cases).
        ("arm: {homedeg: [0]}", "arm.homedeg"),
        ("arm: {locked_joints: [elbo]}", "arm.locked_joints"),
        ("arm: {home_deg: [0, 0, 0]}", "arm.home_deg"),
        ("eye: {neck_yaw_deg: 120}", "eye"),
        ("keyboard: {sound_fraction: 1.5}", "keyboard.sound_fraction"),
        ("arm: [1, 2", "malformed YAML"),
        ("random_seed: abc", "random_seed: expected a whole number"),
        ("exploration: {duration: 0}", "exploration.duration"),
        ("plant_config: {discrete_contact_approximation: tamsi}", "plant_config.discrete_contact_approximation"),
        ("exploration: {vmax_deg_s: [1, 2]}", "exploration.vmax_deg_s"),
        # Values out of range, in every part of the scenario.
        ("random_seed: -3", "random_seed"),
        ("plant_config: {time_step: 0}", "plant_config.time_step"),
        ("simulator_config: {target_realtime_rate: -1}", "simulator_config.target_realtime_rate"),
        ("arm: {kp: [30, 30, -1, 15, 3, 3, 3]}", "arm.kp[2]"),
        ("arm: {servo_period: 0}", "arm.servo_period"),
        ("keyboard: {release_fraction: 0.9}", "keyboard.release_fraction"),
        ("keyboard: {monitor_period: 0}", "keyboard.monitor_period"),
        ("eye: {camera: {width: 0}}", "eye.camera.width"),
        ("eye: {renderer_backend: OSMesa}", "eye.renderer_backend"),
        ("noise: {taxel_blink_probability: 7}", "noise.taxel_blink_probability"),
        ("senses: {skin: {window: 0}}", "senses.skin.window"),
        ("senses: {skin: {threshold: 1.5}}", "senses.skin.threshold"),
        ("senses: {tracker: {period: 0}}", "senses.tracker.period"),
        ("senses: {tracker: {flow: {min_features: 500}}}", "senses.tracker.flow.min_features"),
        ("senses: {tracker: {flow: {anchor_gain: 2}}}", "senses.tracker.flow.anchor_gain"),
        ("senses: {tracker: {flow: {hsv_low: [8, 55]}}}", "senses.tracker.flow.hsv_low"),
        ("senses: {tracker: {flow: {detect_on: edges}}}", "senses.tracker.flow.detect_on"),
        ("exploration: {send_period: 5}", "exploration.send_period"),
        ("exploration: {start: -1}", "exploration.start"),
        # Values of the wrong type (Drake's loader alone names no field).
        ("exploration: {duration: fast}", "exploration.duration: expected a number"),
        ("exploration: {vmin_deg_s: 5}", "exploration.vmin_deg_s: expected a list of numbers"),
        ("senses: {skin: {window: many}}", "senses.skin.window: expected a whole number"),
        ("senses: {tracker: {flow: {use_colour: maybe}}}", "senses.tracker.flow.use_colour: expected true or false"),
        ("eye: {camera: {height: tall}}", "eye.camera.height: expected a whole number"),
        ("plant_config: {time_step: x}", "plant_config.time_step: expected a number"),
        ("arm: {locked_joints: 3}", "arm.locked_joints: expected a list of strings"),
        # Settings that parse but cannot run together (#22).
        (
            "imitation: {modalities: [fingertip, fingertip_depth, touch], search: {press: {mode: row}}}",
            "imitation.modalities: expected proprioception among them with search.neighbours.near 'posture'",
        ),
        ("imitation: {inference: {neighbours: {near: posture}}}", "imitation.inference.neighbours.near"),
        ("imitation: {inference_method: guess}", "imitation.inference_method: expected 'state' or 'change'"),
        ("imitation: {blind_s: -0.5}", "imitation.blind_s: expected a number of seconds in [0, 10]"),
        # Unknown keys, nested too.
        ("senses: {skin: {blinking: 0.1}}", "senses.skin.blinking: unknown key"),
        ("eye: {camera: {widht: 100}}", "eye.camera.widht: unknown key"),
    ],
)
def test_a_bad_value_anywhere_is_refused_at_load_with_one_line_naming_the_dotted_field(text, field):
    with pytest.raises(ScenarioError) as info:
        LoadScenario(data=text)
    message = str(info.value)
    assert field in message, message
    assert "\n" not in message


def test_dump_then_load_rebuilds_a_changed_scenario_field_for_field():
    scenario = Scenario(random_seed=7)
    scenario.eye.camera.width, scenario.eye.camera.height = 240, 180
    scenario.noise.taxel_blink_probability = 0.05
    scenario.senses.tracker.flow.max_features = 50
    scenario.plant_config.time_step = 0.001
    scenario.arm.locked_joints = ["shoulder_yaw"]
    again = LoadScenario(data=DumpScenario(scenario))
    assert DumpScenario(again) == DumpScenario(scenario)
    assert again.eye.camera.width == 240 and again.noise.taxel_blink_probability == 0.05
    assert again.plant_config.time_step == 0.001 and again.arm.locked_joints == ["shoulder_yaw"]
    assert DumpScenario(Scenario()) != DumpScenario(scenario)


def test_a_named_scenario_is_read_from_a_file_of_several(tmp_path):
    path = tmp_path / "many.yaml"
    path.write_text("fast: {random_seed: 3}\nslow: {random_seed: 4}\n")
    assert LoadScenario(filename=path, scenario_name="slow").random_seed == 4
    with pytest.raises(ScenarioError, match="scenario_name 'medium' not found"):
        LoadScenario(filename=path, scenario_name="medium")
