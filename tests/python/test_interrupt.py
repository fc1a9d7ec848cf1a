"""Ctrl-C during long native calls (issue 16, "Interrupts"): the call stops with
KeyboardInterrupt within a fraction of a second, never a PanicException (the
NumPy capsule is fetched at import, not in the first long call).

Each run is a subprocess: a ~10 s `simulate` (or state-space `frf`, or one
native call of Monte-Carlo samples) as the
process's first call that touches NumPy arrays, SIGINT 1 s into it; the test
measures the time from the signal to the process's exit."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

#: The child: the thesis plant, then one long call (about 10 s on the reference machine) as the
#: process's first call that touches NumPy arrays; after the KeyboardInterrupt a short call
#: shows the process is usable.
CHILD = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    import modalspace as ms

    beam = ms.simply_supported_beam(n_modes=6, damping=0.01)
    plant = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])
    design = ms.imsc_pole_placement(plant, [1], damping=0.7)

    def simulate(n_steps):
        # Closed loop, RK4, decimated so that memory stays small.
        return ms.simulate(plant, dt_s=1e-5, n_steps=n_steps, controller=design,
                           disturbances=[ms.Signal.step(1.0)], keep_states=False, decimation=1000)

    def frf(n_f):
        # A dense 200-state system on the LU kernel: about 2.5 ms per frequency.
        rng = np.random.default_rng(1)
        a = rng.standard_normal((200, 200)) / 20 - 2 * np.eye(200)
        system = (a, np.ones((200, 1)), np.ones((1, 200)), np.zeros((1, 1)))
        return ms.frf(system, np.linspace(1.0, 100.0, n_f), method="lu")

    def monte_carlo(n):
        # One native call of n Monte-Carlo samples (about 40 us each) on one thread.
        observer = ms.luenberger(plant, [1], factor=2.0)
        return ms.RobustProblem(plant, design, observer, threads=1).samples(0, 0, n)

    long_call, short_call = {"simulate": (lambda: simulate(20_000_000), lambda: simulate(1000)),
                             "frf": (lambda: frf(4000), lambda: frf(3)),
                             "monte_carlo": (lambda: monte_carlo(250_000), lambda: monte_carlo(10))}[sys.argv[1]]
    print("ready", flush=True)
    start = time.monotonic()
    try:
        long_call()
    except KeyboardInterrupt:
        print("interrupted after %.3f s" % (time.monotonic() - start), flush=True)
        short_call()
        print("usable after", flush=True)
        raise
    print("finished without interrupt", flush=True)
    """
)

#: The bound on the latency from SIGINT to exit (s); measured 0.02-0.03 s (simulate), 0.15-0.17 s
#: (frf) and 0.04 s (monte_carlo),
#: each including the short call after the interrupt.
MAX_LATENCY_S = 1.0


def _default_sigint():
    """The child's SIGINT at its default before exec: a test run started in the background of a
    shell without job control inherits SIGINT ignored, and Python then installs no
    KeyboardInterrupt handler (seen: a CI run under `(nohup ... &)` failed this test so)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("call", ["simulate", "frf", "monte_carlo"])
def test_sigint_stops_a_long_call_with_keyboard_interrupt(call):
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, call],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        assert proc.poll() is None, "the run ended before the signal: not a long call"
        sent = time.monotonic()
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        latency = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    print(f"{call}: SIGINT to exit {latency:.3f} s")
    assert "PanicException" not in err, err
    assert "KeyboardInterrupt" in err.splitlines()[-1], err
    assert "interrupted after" in out and "usable after" in out, out
    assert "finished without interrupt" not in out
    assert latency < MAX_LATENCY_S, f"SIGINT to exit took {latency:.3f} s"


def test_an_uninterrupted_call_returns_its_result():
    # The worker thread and the signal checks change nothing without a signal.
    import modalspace as ms

    beam = ms.simply_supported_beam(n_modes=6, damping=0.01)
    plant = beam.state_space(actuators=[(11, "y")], disturbances=[(6, "y")], sensors=[(10, "y", "displacement")])
    r = ms.simulate(plant, dt_s=1e-4, n_steps=3000, disturbances=[ms.Signal.step(1.0)])
    assert len(r.t) == 3000 and r.y.shape == (3000, 1)
    assert abs(r.y[-1, 0]) > 0


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-s", "-q"]))
