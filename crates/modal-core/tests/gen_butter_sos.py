"""Generates the scipy reference constants of tests/spillover_filter.rs (run once, pasted)."""
import numpy as np
import scipy.signal as sg

for order, fc, fs in [(2, 100.0, 1000.0), (4, 50.0, 2000.0), (6, 30.0, 5000.0)]:
    sos = sg.butter(order, fc, output="sos", fs=fs)
    print(f"// butter({order}, {fc}, output='sos', fs={fs})")
    print("&[" + ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in sos) + "],")
    x = np.zeros(8)
    x[0] = 1.0
    print("// sosfilt impulse response, 8 samples")
    print("&[" + ", ".join(repr(float(v)) for v in sg.sosfilt(sos, x)) + "],")
