"""Shared fixtures: the thesis 5.2.2.1 plant (tests/fixtures/thesis-figures.md section 3).

The analytic simply supported beam (6 modes, 1 % damping every mode),
disturbance at node 6, displacement sensor at node 10, actuator at node 11;
mode 1 by IMSC pole placement to damping 1/sqrt(2), and a Luenberger
observer on mode 1 at 2x the plant poles. Every fixture is rebuilt per test
(function scope), as the helpers they replace were, so no test sees
another's objects.
"""

import numpy as np
import pytest

import modalspace as ms

#: The design damping of mode 1.
ZD = 1 / np.sqrt(2)

#: The 5.2.2.1 inputs and outputs, as keyword arguments of `state_space`.
THESIS_IO = dict(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])


@pytest.fixture
def thesis_beam():
    """The analytic thesis beam: 6 modes, 1 % damping (the library's defaults, spelled out)."""
    return ms.simply_supported_beam(n_modes=6, damping=0.01)


@pytest.fixture
def thesis_io():
    """A fresh copy of THESIS_IO (tests may replace an entry, e.g. the actuator)."""
    return {k: list(v) for k, v in THESIS_IO.items()}


@pytest.fixture
def thesis_plant(thesis_beam, thesis_io):
    """Thesis 5.2.2.1: disturbance node 6, displacement sensor node 10, actuator node 11."""
    return thesis_beam.state_space(**thesis_io)


@pytest.fixture
def thesis_design(thesis_plant):
    """IMSC pole placement of mode 1 to damping 1/sqrt(2)."""
    return ms.imsc_pole_placement(thesis_plant, [1], damping=ZD)


@pytest.fixture
def thesis_observer(thesis_plant):
    """Luenberger observer on mode 1 at 2x the plant poles (stable by the spillover analysis)."""
    return ms.luenberger(thesis_plant, [1], factor=2.0)


#: What test_probe found, for the terminal summary.
_PROBE = {}


@pytest.fixture
def probe_report():
    """A dict the boundary probe fills with its counts (printed at the end of the run)."""
    return _PROBE


def pytest_terminal_summary(terminalreporter):
    counts = _PROBE.get("counts")
    if not counts:
        return
    terminalreporter.section("boundary probe (tests/python/test_probe.py)")
    cols = ["tried", "clean", "panic", "kill", "hang", "wrong"]
    terminalreporter.write_line(f"{'category':<16}" + "".join(f"{c:>7}" for c in cols))
    for category, row in counts.items():
        terminalreporter.write_line(f"{category:<16}" + "".join(f"{row[c]:>7}" for c in cols))
    for c, n, o, m in _PROBE.get("failures", []):
        terminalreporter.write_line(f"  [{c}] {n}: {o}: {m[:300]}")
