"""The sensor model of the simulated SCARA: what a 500 Hz real-time target
sees of the arm through incremental encoders on the motor shafts.

Per joint and per sample ``k`` (sample time ``dt``):

1. encoder quantisation: the motor shaft turns ``gear`` times the joint, and
   the encoder counts ``counts_per_rev`` per motor revolution, so the joint
   angle is known to ``2π / (counts_per_rev · gear)`` rad;
2. velocity: the backward difference of the quantised angles, ``Δq / dt``,
   through a low-pass Butterworth filter (the seed's arm estimates velocity
   this way and names its quantisation noise as a limit, seed 000 §5.1);
3. a measurement delay of a whole number of samples (read, compute, write on
   the real-time target).

The model keeps its state (last count, filter state, delay line) from one call
to the next, so consecutive cycles of repetitive control see one continuous
signal, as on hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repetita.signals.lowpass import LowPass, butterworth

__all__ = ["SensorModel", "SensorParams", "pop_sensor_table"]


@dataclass(frozen=True)
class SensorParams:
    """Settings of the encoder, velocity estimate and delay.

    Attributes
    ----------
    counts_per_rev : float
        Encoder counts per motor revolution, before the gearbox. Default 2000:
        a 500-line encoder read in quadrature (4 counts per line), the usual
        entry-level encoder on a Maxon RE30. 0 disables quantisation.
    velocity_cutoff : float
        Cut-off of the velocity filter, Hz. Default 50 Hz: ten times the
        highest frequency with noticeable content in a 1.4 s move, and a fifth
        of the 250 Hz Nyquist frequency, where the differenced quantisation
        noise lives.
    velocity_order : int
        Order of the Butterworth filter (default 2).
    delay : int
        Measurement delay in samples (default 1, i.e. 2 ms at 500 Hz: one
        controller period from reading the encoders to using the value).
    position_noise : float
        Standard deviation of extra white noise on the joint angle before
        quantisation, rad (default 0: the quantisation is the noise).
    seed : int
        Seed of the noise generator.
    """

    counts_per_rev: float = 2000.0
    velocity_cutoff: float = 50.0
    velocity_order: int = 2
    delay: int = 1
    position_noise: float = 0.0
    seed: int = 0

    def __post_init__(self):
        # Written so that nan and inf are refused too.
        if not (np.isfinite(self.counts_per_rev) and self.counts_per_rev >= 0):
            raise ValueError("counts_per_rev must be non-negative")
        if not (np.isfinite(self.velocity_cutoff) and self.velocity_cutoff > 0):
            raise ValueError("velocity_cutoff must be positive")
        if not (self.velocity_order >= 1 and float(self.velocity_order).is_integer()):
            raise ValueError("velocity_order must be a whole number, at least 1")
        if not (self.delay >= 0 and float(self.delay).is_integer()):
            raise ValueError("delay must be a non-negative whole number of samples")
        if not (np.isfinite(self.position_noise) and self.position_noise >= 0):
            raise ValueError("position_noise must be non-negative")
        if not (self.seed >= 0 and float(self.seed).is_integer()):
            raise ValueError("seed must be a non-negative whole number")


class SensorModel:
    """Encoders, differenced and filtered velocity, and delay for ``n`` joints.

    Parameters
    ----------
    params : SensorParams
    gear : sequence of float, shape (n,)
        Gear ratio between each motor and the angle it measures (rad/rad).
    dt : float
        Sample time, s.
    """

    def __init__(self, params: SensorParams, gear, dt: float):
        self.params = params
        self.gear = np.asarray(gear, float)
        self.dt = float(dt)
        self.n = len(self.gear)
        nyquist = 0.5 / self.dt
        if params.velocity_cutoff >= nyquist:
            raise ValueError(
                f"velocity_cutoff {params.velocity_cutoff:g} Hz must be below the "
                f"Nyquist frequency {nyquist:g} Hz"
            )
        self._filter = LowPass(
            *butterworth(params.velocity_order, params.velocity_cutoff / nyquist)
        )
        self._rng = np.random.default_rng(params.seed)
        self.reset(np.zeros(self.n))

    @property
    def resolution(self) -> np.ndarray:
        """Joint-angle quantum per joint, rad, shape (n,) (0 without quantisation)."""
        if self.params.counts_per_rev == 0:
            return np.zeros(self.n)
        return 2 * np.pi / (self.params.counts_per_rev * self.gear)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        """Joint angles as the encoders report them, same shape as ``q`` (..., n).

        Parameters
        ----------
        q : ndarray, shape (..., n)
            True joint angles, rad; rounded to the encoder resolution
            (unchanged for ideal encoders).

        Returns
        -------
        ndarray, shape (..., n)
        """
        res = self.resolution
        if not np.any(res):
            return np.asarray(q, float)
        q = np.asarray(q, float)
        if q.ndim < 2:
            return np.rint(q / res) * res
        return self._quantise_channels(np.ascontiguousarray(q.T)).T

    def _quantise_channels(self, qt: np.ndarray) -> np.ndarray:
        """:meth:`quantise` of channel-major angles ``qt`` (n, ...), the samples last.

        The same arithmetic as on ``(..., n)``: numpy's loops over a last axis
        of n = 2 values cost about ten times those over the samples of a
        channel (measured 20 µs against 2 µs for one cycle of 1600 samples).
        """
        res = self.resolution.reshape((-1,) + (1,) * (qt.ndim - 1))
        if not np.any(res):
            return qt
        out = qt / res
        np.rint(out, out=out)
        out *= res
        return out

    def reset(self, q0, qd0=None) -> None:
        """Set the internal state as if the arm had been at ``q0`` (moving at ``qd0``) for long.

        Parameters
        ----------
        q0 : array_like, shape (n,)
            Joint angles, rad.
        qd0 : array_like, shape (n,), optional
            Joint velocities, rad/s; default zero.
        """
        q0 = np.asarray(q0, float)
        qd0 = np.zeros(self.n) if qd0 is None else np.asarray(qd0, float)
        self._last = self.quantise(q0) - qd0 * self.dt
        self._zi = self._filter.steady_state(qd0)
        d = int(self.params.delay)
        self._delay_q = np.tile(self.quantise(q0), (d, 1))
        self._delay_v = np.tile(qd0, (d, 1))

    def measure(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller reads at the samples of one cycle.

        Parameters
        ----------
        q : ndarray, shape (N, n)
            True joint angles at the sample instants, rad.

        Returns
        -------
        q_meas, qd_meas : ndarray, shape (N, n)
            Quantised, delayed angles (rad) and filtered, delayed velocity
            estimates (rad/s).
        """
        q = np.asarray(q, float)
        if self.params.position_noise > 0:
            q = q + self._rng.normal(0.0, self.params.position_noise, q.shape)
        # Channel-major (n, N) until the delay line (see _quantise_channels).
        qq_t = self._quantise_channels(np.ascontiguousarray(q.T))
        diff_t = np.empty_like(qq_t)
        diff_t[:, 0] = qq_t[:, 0] - self._last
        np.subtract(qq_t[:, 1:], qq_t[:, :-1], out=diff_t[:, 1:])
        diff_t /= self.dt
        self._last = qq_t[:, -1].copy()
        qq = qq_t.T
        v, self._zi = self._filter.run(diff_t.T, self._zi)
        d = int(self.params.delay)
        if d == 0:
            return qq, v
        q_all = np.vstack([self._delay_q, qq])
        v_all = np.vstack([self._delay_v, v])
        self._delay_q, self._delay_v = q_all[-d:].copy(), v_all[-d:].copy()
        return q_all[: len(qq)], v_all[: len(qq)]


def pop_sensor_table(data: dict, where: str) -> dict:
    """Take a plant file's ``[sensor]`` table out of ``data`` as dataclass overrides.

    Parameters
    ----------
    data : dict
        The plant file's table, changed in place (``sensor`` removed).
    where : str
        Location named in error messages.

    Returns
    -------
    dict
        ``{"sensor": SensorParams}`` when the table is there, else empty.
    """
    from repetita.config import dataclass_from_mapping

    if "sensor" not in data:
        return {}
    return {"sensor": dataclass_from_mapping(SensorParams, data.pop("sensor"), f"{where} [sensor]")}
