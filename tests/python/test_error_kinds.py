"""The shared bad-input table (tests/fixtures/error_kinds.json) through Python and the CLI:
each case must raise InputError / ComputationError (Python) and exit 2 / 1 (CLI) as the table's
kind says. crates/modal-core/tests/error_kinds.rs runs the same table through the Rust API, so
the three front ends classify every case alike (issue 15)."""

import json
import pathlib
import shutil
import subprocess

import pytest

import modalspace as ms

TABLE = json.loads((pathlib.Path(__file__).resolve().parents[1] / "fixtures" / "error_kinds.json").read_text())
CASES = {c["name"]: c for c in TABLE["cases"]}
PYTHON_CLASS = {"input": ms.InputError, "computation": ms.ComputationError}
EXIT_CODE = {"input": 2, "computation": 1}


def plant(damping=0.01, sensor=10, actuator=(11, "y")):
    beam = ms.simply_supported_beam(n_modes=6, damping=damping)
    return beam.state_space(actuators=[actuator], disturbances=[(6, "y")], sensors=[(sensor, "y", "displacement")])


PYTHON = {
    "luenberger-factor-nan": lambda: ms.luenberger(plant(), [1], factor=float("nan")),
    "luenberger-factor-negative": lambda: ms.luenberger(plant(), [1], factor=-2.0),
    "kalman-sensor-noise-negative": lambda: ms.kalman(plant(), [1], process_noise=1.0, sensor_noise=-1.0),
    "kalman-sensor-noise-zero": lambda: ms.kalman(plant(), [1], process_noise=1.0, sensor_noise=0.0),
    "kalman-undetectable-undamped": lambda: ms.kalman(plant(0.0, 11), [1, 2], process_noise=1.0, sensor_noise=1e-12),
    "imsc-uncontrollable-mode": lambda: ms.imsc_pole_placement(plant(), [2], damping=0.7),
    "imsc-damping-above-one": lambda: ms.imsc_pole_placement(plant(), [1], damping=1.5),
    "sensor-unknown-node": lambda: plant(sensor=99),
    "kalman-sensor-noise-wrong-length": lambda: ms.kalman(plant(), [1], process_noise=1.0, sensor_noise=[1.0, 2.0]),
    "imsc-damping-wrong-length": lambda: ms.imsc_pole_placement(plant(), [1], damping=[0.7, 0.5]),
    "imsc-damping-nan": lambda: ms.imsc_pole_placement(plant(), [1], damping=float("nan")),
    "actuator-unknown-node": lambda: plant(actuator=(99, "y")),
    "actuator-unknown-dof": lambda: plant(actuator=(11, "z")),
}


def case_file(damping=0.01, sensor=10, modes="[1]", observer=None, controller_damping=0.7, actuator=(11, "y")):
    obs = f"observer = {observer}\n" if observer else ""
    return f"""title = "error kinds"
[model]
source = "beam"
n_modes = 6
damping = {damping}

[[actuators]]
name = "actuator"
node = {actuator[0]}
dof = "{actuator[1]}"

[[disturbances]]
name = "disturbance"
node = 6
dof = "y"

[[sensors]]
name = "sensor"
node = {sensor}
dof = "y"
quantity = "displacement"

[control]
modes = {modes}
{obs}
[[control.controllers]]
type = "imsc-pole-placement"
damping = {controller_damping}
"""


CLI = {
    "luenberger-factor-nan": case_file(observer='{ type = "luenberger", factor = nan }'),
    "luenberger-factor-negative": case_file(observer='{ type = "luenberger", factor = -2.0 }'),
    "kalman-sensor-noise-negative": case_file(observer='{ type = "kalman", process_noise = 1.0, sensor_noise = -1.0 }'),
    "kalman-sensor-noise-zero": case_file(observer='{ type = "kalman", process_noise = 1.0, sensor_noise = 0.0 }'),
    "kalman-undetectable-undamped": case_file(
        damping=0.0, sensor=11, observer='{ type = "kalman", process_noise = 1.0, sensor_noise = 1e-12, modes = [1, 2] }'
    ),
    "imsc-uncontrollable-mode": case_file(modes="[2]"),
    "imsc-damping-above-one": case_file(controller_damping=1.5),
    "sensor-unknown-node": case_file(sensor=99),
    "kalman-sensor-noise-wrong-length": case_file(
        observer='{ type = "kalman", process_noise = 1.0, sensor_noise = [1.0, 2.0] }'
    ),
    "imsc-damping-wrong-length": case_file(controller_damping="[0.7, 0.5]"),
    "imsc-damping-nan": case_file(controller_damping="nan"),
    "actuator-unknown-node": case_file(actuator=(99, "y")),
    "actuator-unknown-dof": case_file(actuator=(11, "z")),
}


def test_every_case_has_a_python_call_and_a_case_file():
    assert set(PYTHON) == set(CASES) == set(CLI)


@pytest.mark.parametrize("name", sorted(CASES))
def test_python_classifies_as_the_table(name):
    with pytest.raises(ms.ModalSpaceError) as info:
        PYTHON[name]()
    assert type(info.value) is PYTHON_CLASS[CASES[name]["kind"]], f"{name}: {info.value!r}"


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_cli_classifies_as_the_table(name, tmp_path):
    path = tmp_path / f"{name}.toml"
    path.write_text(CLI[name])
    p = subprocess.run([shutil.which("modalspace"), "check", str(path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == EXIT_CODE[CASES[name]["kind"]], f"{name}: exit {p.returncode}: {p.stderr}"
    assert p.stderr.strip(), f"{name}: an error message on stderr"


def test_the_base_case_file_checks_clean(tmp_path):
    path = tmp_path / "base.toml"
    path.write_text(case_file(observer='{ type = "luenberger", factor = 2.0 }'))
    p = subprocess.run([shutil.which("modalspace"), "check", str(path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
