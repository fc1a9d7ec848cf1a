"""Time python-control's frequency_response on the thesis 5.2.2.1 closed loop.

The matrices are the ones modalspace assembles (IMSC pole placement of mode 1
of the simply supported beam, Luenberger observer on all 6 modes at 5x,
24 states), written by the example `frf_dump` (benches/examples/frf_dump.rs):

    cargo run --release -p modal-benches --example frf_dump   # writes target/tmp/frf_5221_closed_loop.txt
    python3 benches/frf_peers.py [target/tmp/frf_5221_closed_loop.txt]

Prints the median time of `control.frequency_response(sys, omega)` at 1000
frequencies 1-1000 Hz (as the criterion bench `frf` uses), the same with
scipy.signal.freqresp, and the accuracy of each against an mpmath (50 digit)
reference at 25 of the frequencies. Needs: pip install control scipy mpmath.
"""

import sys
import time

import control
import mpmath as mp
import numpy as np
import scipy
import scipy.signal


def load(path):
    mats, lines, i = {}, open(path).read().split("\n"), 0
    while i < len(lines) and lines[i].strip():
        name, r, c = lines[i].split()
        r, c = int(r), int(c)
        mats[name] = np.array([[float(x) for x in lines[i + 1 + k].split()] for k in range(r)])
        i += 1 + r
    return mats


def median_time(f, repeat=15):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "target/tmp/frf_5221_closed_loop.txt"
    m = load(path)
    a, b, c, d = m["a"], m["b_w"], m["c_y"], m["d_y"]
    sys_ = control.ss(a, b, c, d)
    f_hz = np.linspace(1.0, 1000.0, 1000)
    omega = 2 * np.pi * f_hz
    t_ctrl = median_time(lambda: control.frequency_response(sys_, omega))
    lti = scipy.signal.StateSpace(a, b, c, d)
    t_scipy = median_time(lambda: scipy.signal.freqresp(lti, w=omega))
    resp = control.frequency_response(sys_, omega)
    h_ctrl = np.asarray(resp.complex).reshape(-1)
    h_scipy = scipy.signal.freqresp(lti, w=omega)[1].reshape(-1)
    # mpmath reference at every 40th frequency.
    mp.mp.dps = 50
    am, bm, cm = mp.matrix(a.tolist()), mp.matrix(b.tolist()), mp.matrix(c.tolist())
    n = a.shape[0]
    err_ctrl = err_scipy = 0.0
    for k in range(0, 1000, 40):
        s = 2j * mp.pi * mp.mpf(f_hz[k])
        x = mp.lu_solve(s * mp.eye(n) - am, bm)
        ref = complex((cm * x)[0] + d[0, 0])
        err_ctrl = max(err_ctrl, abs(h_ctrl[k] - ref) / abs(ref))
        err_scipy = max(err_scipy, abs(h_scipy[k] - ref) / abs(ref))
    print(f"python {sys.version.split()[0]}, control {control.__version__}, numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"states {n}, frequencies {len(omega)}")
    print(f"control.frequency_response: {t_ctrl * 1e3:.3f} ms, max rel error {err_ctrl:.1e}")
    print(f"scipy.signal.freqresp:      {t_scipy * 1e3:.3f} ms, max rel error {err_scipy:.1e}")


if __name__ == "__main__":
    main()
