"""Plain-object reports (to_dict) and the optional matplotlib helpers."""

import sys

import numpy as np
import pytest

import modalspace as ms

def test_design_reports_to_dict(thesis_plant, thesis_design, thesis_observer):
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    d = design.to_dict()
    assert d["modes"] == [1] and d["exact"] is True
    np.testing.assert_allclose(np.array(d["K"]), design.K, rtol=0)
    assert d["g"] == design.g and d["h"] == design.h
    o = obs.to_dict()
    np.testing.assert_allclose(np.array(o["L"]), obs.L, rtol=0)
    np.testing.assert_allclose(np.array(o["poles"]), obs.poles, rtol=0)
    fb = ms.coupled_lqr(plant, [1, 2]).to_dict()
    assert fb["modes"] == [1, 2] and len(fb["poles"]) == 4


def test_plot_helpers_with_agg(thesis_plant, thesis_design, thesis_observer):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    plant, design, obs = thesis_plant, thesis_design, thesis_observer
    r = ms.simulate(plant, dt_s=1e-4, n_steps=500, disturbances=[ms.Signal.step()], controller=design, observer=obs)
    ax = r.plot()
    assert len(ax) == 2
    np.testing.assert_array_equal(ax[0].lines[0].get_ydata(), r.y[:, 0])
    np.testing.assert_array_equal(ax[1].lines[0].get_ydata(), r.u[:, 0])
    h = ms.frf(plant, np.linspace(1, 200, 50))
    ax = h.plot()
    np.testing.assert_allclose(ax[0].lines[0].get_ydata(), h.magnitude_db[:, 0, 0])


def test_plot_without_matplotlib_names_the_extra(monkeypatch, thesis_plant):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    plant = thesis_plant
    r = ms.simulate(plant, dt_s=1e-4, n_steps=5)
    with pytest.raises(ImportError, match=r"pip install modalspace\[plot\]"):
        r.plot()
