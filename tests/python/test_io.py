"""Reading real modal files from Python (figures from the fixtures' ORIGIN.md
and the CalculiX run)."""

from pathlib import Path

import numpy as np
import pytest

import modalspace as ms

FIX = Path(__file__).resolve().parents[1] / "fixtures"


def test_uff_written_by_pyuff_and_the_real_files():
    m, rep = ms.read_model(FIX / "uff55_translation.uff")
    assert (len(m.node_ids), m.dofs, m.n_modes) == (4, ["x", "y", "z"], 3)
    np.testing.assert_allclose(m.frequencies_hz, [10.0, 12.0, 13.0])
    assert rep["format"] == "Uff" and rep["mass_normalisation"] == "unknown"
    nx, rep = ms.read_model(FIX / "NX_simulation_output.uff")
    assert len(nx.node_ids) == 18 and nx.n_modes == 176
    assert nx.frequencies_hz[0] == pytest.approx(23383.2, rel=1e-5)
    assert rep["mass_normalisation"] == "stated"
    assert rep["coordinate_systems"] == "transformed-to-global"


def test_nastran_f06_is_rescaled_to_unit_generalised_mass():
    m, rep = ms.read_model(FIX / "nastran" / "beam_modes.f06")
    assert len(m.node_ids) == 12 and m.n_modes == 10 and len(m.dofs) == 6
    assert m.frequencies_hz[0] == pytest.approx(456.6603, rel=1e-6)
    assert rep["format"] == "NastranF06" and rep["mass_normalisation"] == "rescaled"


def test_calculix_bracket_and_from_file():
    m = ms.ModalModel.from_file(FIX.parents[1] / "crates" / "modal-cli" / "data" / "bracket.frd")
    assert len(m.node_ids) == 1430 and m.n_modes == 10
    assert m.frequencies_hz[0] == pytest.approx(37.037, rel=1e-4)
    plant = m.state_space(actuators=[(625, "y")], sensors=[(1425, "y", "acceleration")])
    assert plant.A.shape == (20, 20)


def test_bad_files(tmp_path):
    with pytest.raises(OSError):
        ms.read_model(tmp_path / "missing.uff")
    bad = tmp_path / "bad.txt"
    bad.write_text("hello, this is not modal data\n")
    with pytest.raises(ms.InputError, match="bad.txt"):
        ms.read_model(bad)
    truncated = tmp_path / "trunc.uff"
    truncated.write_text("".join((FIX / "uff55_translation.uff").read_text().splitlines(True)[:20]))
    with pytest.raises(ms.InputError, match="line"):
        ms.read_model(truncated)
