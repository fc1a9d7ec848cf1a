"""Robustness of a designed loop to model error: :func:`robustness`.

The controller and observer stay as designed on the nominal model; the
structure they run on changes within an uncertainty description. The
numerics (margins, every sample, the worst-case search, the summary) run
in modal-core; this module only spreads the samples over native threads
(the GIL released) or over a Dask cluster, and wraps the result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from . import _native

__all__ = ["robustness", "RobustnessResult"]

#: Samples per native call: Ctrl-C is honoured between calls.
_LOCAL_CHUNK = 2000


def _chunk_samples(problem, seed, start, count):
    """One Dask task: samples start .. start + count (module-level so that
    workers can unpickle it)."""
    return problem.samples(seed, start, count)


def _concat(parts):
    keys = parts[0].keys()
    return {k: np.concatenate([p[k] for p in parts], axis=0) for k in keys}


@dataclass
class RobustnessResult:
    """The robustness of one loop.

    margins: dict of the nominal loop's margins: ``"frequency_shift"``
    (low, high) destabilising factors of every natural frequency (nan where
    none within the search range); ``"per_mode_shift"`` {mode: (low,
    high)}; ``"delay_s"`` the smallest destabilising actuator delay (s);
    ``"gain_db"`` {actuator: (low_db, high_db)} gain margins of each
    actuator loop with the others closed; ``"disk"`` the multiloop balanced
    disk margin (``alpha``, ``gain`` factors, ``gain_db``, ``phase_deg``,
    ``frequency_hz``); ``"disk_per_actuator"``; ``"stable"`` and
    ``"max_real_part"`` (1/s) of the nominal loop; ``"sampled"`` (with
    sample_time_s, else None): ``sample_time_s``, ``spectral_radius``,
    ``stable`` and ``delay_s`` of the sampled loop.

    probability_unstable: share of unstable samples, with
    confidence_interval its 95 % Wilson interval. samples: dict of arrays
    (``index``, ``seed``, ``max_real_part`` 1/s, ``delay_s``, ``stable``,
    ``spectral_radius`` (sampled loop; nan without one), ``reductions_db``
    (n, n_controlled)). summary: percentiles of the
    largest real part and of each controlled mode's reduction (dB, stable
    samples). worst: the sample with the largest real part (``index``,
    ``seed``, ``perturbation``); worst_case: the pattern search over the
    uncertainty box started from it (None with worst_case=False).
    """

    margins: dict
    probability_unstable: float
    confidence_interval: tuple
    samples: dict
    summary: dict
    worst: Optional[dict]
    worst_case: Optional[dict]
    seed: int
    controlled: list = field(default_factory=list)
    _problem: Any = None

    def sample(self, seed: int) -> dict:
        """The perturbation and closed-loop eigenvalues of the sample of
        `seed` (e.g. ``result.worst["seed"]``), bit for bit as the run
        computed them."""
        return {
            "perturbation": self._problem.perturbation(seed),
            "eigenvalues": self._problem.sample_eigenvalues(seed),
            "A": self._problem.closed_matrix(seed),
        }

    def to_dict(self) -> dict:
        """Plain Python values (arrays as lists), JSON-serialisable."""
        return {
            "margins": _plain(self.margins),
            "probability_unstable": self.probability_unstable,
            "confidence_interval": list(self.confidence_interval),
            "n_samples": int(len(self.samples["index"])),
            "summary": _plain(self.summary),
            "worst": _plain(self.worst),
            "worst_case": _plain(self.worst_case),
            "seed": self.seed,
            "controlled": list(self.controlled),
        }

    def plot(self, axes=None):
        """Histogram of the samples' largest real part and, per controlled
        mode, the histogram of its reduction; returns the axes."""
        from .results import _pyplot

        plt = _pyplot()
        n = 1 + len(self.controlled)
        if axes is None:
            _, axes = plt.subplots(1, n, figsize=(4.5 * n, 3.5), squeeze=False)
            axes = axes[0]
        a = self.samples["max_real_part"]
        axes[0].hist(a[np.isfinite(a)], bins=50, color="0.4")
        axes[0].axvline(0.0, color="r", lw=1)
        axes[0].set_xlabel("largest real part (1/s)")
        axes[0].set_ylabel("samples")
        axes[0].set_title(f"P(unstable) = {self.probability_unstable:.3g}")
        red = self.samples["reductions_db"]
        for k, mode in enumerate(self.controlled):
            v = red[:, k]
            axes[k + 1].hist(v[np.isfinite(v)], bins=40, color="C0")
            axes[k + 1].set_xlabel(f"mode {mode} reduction (dB)")
        return axes


def _plain(v):
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def robustness(
    plant,
    controller,
    observer=None,
    *,
    uncertainty: Optional[dict] = None,
    n_samples: int = 1000,
    seed: int = 0,
    client=None,
    prefilter: Optional[dict] = None,
    controlled: Optional[list] = None,
    disturbance: int = 0,
    sensor: int = 0,
    reductions: bool = True,
    shift_range: tuple = (0.5, 2.0),
    threads: int = 0,
    worst_case: bool = True,
    chunk_size: Optional[int] = None,
    sample_time_s: Optional[float] = None,
) -> RobustnessResult:
    """Margins and a Monte-Carlo of a loop over model error.

    plant: the nominal StateSpace (every modelled mode). controller: an
    ImscDesign or StateFeedback; observer: an Observer whose modes include
    the controller's (its gain is widened onto them), or None for
    true-state feedback. prefilter: {"order", "cutoff_hz", "btype"} analog
    Butterworth on every sensor (as closed_loop_filtered).

    uncertainty: dict of relative errors, each a bound (uniform on
    [-bound, bound]) or {"bound", "distribution": "uniform" | "normal",
    "sigma"} (normal truncated at the bound, 3 sigma by default):
    ``frequency`` and ``damping`` (per mode), ``actuator_shape`` (per mode
    and actuator), ``sensor_shape`` (per sensor and mode),
    ``actuator_gain``, ``sensor_gain``; ``delay_s`` an actuator delay (s,
    sampled as |value|); ``residual_modes`` a StateSpace of the same
    actuators and sensors with more modes (its extra modes join every
    structure).

    n_samples structures are drawn from `seed` (sample i from its own
    counter-based stream: the result does not depend on threads, chunks or
    workers). client: a ``dask.distributed.Client`` to spread the samples
    over its workers in chunks (bit-identical to the local run). Reductions
    (dB, from `disturbance` to `sensor`, at each controlled resonance) can be
    switched off for speed. threads: native threads (0: all cores).

    sample_time_s: the loop as the runtime runs it, sampled at this period
    (s): the discrete observer controller (ZOH, observer poles mapped by
    exp(s Ts), as ``RuntimeController``) on the exactly discretised
    structure, the actuator delay exact (whole and fractional samples).
    Every sample's ``stable`` is then the sampled loop's (its
    ``spectral_radius`` below 1) and ``margins["sampled"]`` gives its
    spectral radius and delay margin (s); the other margins stay the analog
    loop's. Needs an observer; not with a prefilter.
    """
    if not _is_int(n_samples) or n_samples < 1:
        raise _native_input_error(f"n_samples: expected an integer >= 1, got {n_samples!r}")
    if not _is_int(seed) or not 0 <= seed < 2**64:
        raise _native_input_error(f"seed: expected an integer in [0, 2**64), got {seed!r}")
    if not _is_int(threads) or threads < 0:
        raise _native_input_error(f"threads: expected an integer >= 0 (0: all cores), got {threads!r}")
    if chunk_size is not None and (not _is_int(chunk_size) or chunk_size < 1):
        raise _native_input_error(f"chunk_size: expected an integer >= 1 or None, got {chunk_size!r}")
    problem = _native.RobustProblem(
        plant,
        controller,
        observer,
        uncertainty=uncertainty,
        prefilter=prefilter,
        controlled=controlled,
        disturbance=disturbance,
        sensor=sensor,
        reductions=reductions,
        shift_range=tuple(shift_range),
        threads=int(threads),
        sample_time_s=sample_time_s,
    )
    margins = problem.margins()
    n, seed = int(n_samples), int(seed)
    if client is None:
        step = int(chunk_size or _LOCAL_CHUNK)
        parts = [problem.samples(seed, s, min(step, n - s)) for s in range(0, n, step)]
    else:
        step = int(chunk_size or 0) or max(1, -(-n // (4 * max(1, len(client.scheduler_info()["workers"])))))
        starts = list(range(0, n, step))
        shared = client.scatter(problem, broadcast=True)
        futures = client.map(
            _chunk_samples,
            [shared] * len(starts),
            [seed] * len(starts),
            starts,
            [min(step, n - s) for s in starts],
            pure=False,
        )
        parts = client.gather(futures)
    samples = _concat(parts)
    summary = problem.summarize(seed, samples)
    worst = summary.pop("worst")
    wc = problem.worst_case(worst["seed"]) if (worst_case and worst is not None) else None
    return RobustnessResult(
        margins=margins,
        probability_unstable=summary["probability_unstable"],
        confidence_interval=tuple(summary["confidence_95"]),
        samples=samples,
        summary=summary,
        worst=worst,
        worst_case=wc,
        seed=seed,
        controlled=problem.controlled,
        _problem=problem,
    )


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _native_input_error(msg):
    from .errors import InputError

    return InputError(msg)
