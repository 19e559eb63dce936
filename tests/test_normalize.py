"""The guarded normalization (glsl/include/vectors.glsl, ``safe_length_normalize``), probed on the device.

In float32 and float64 it scales v by a power of two made from the exponent
of max |v_i| (exact), then takes the plain formula on the scaled vector, with
no branch. The claims checked here, in float32 and in float64:

- where |v|^2 is inside the precision's range (the plain formula neither
  overflows nor underflows), the unit vector and the length are the very
  bits of the plain formula ``v * inversesqrt(dot(v, v))``,
  ``sqrt(dot(v, v))`` evaluated on the same device, even where a component
  of the unit vector is subnormal;
- outside that range (float32 components up to 3e38 or down to 1e-37,
  float64 ones from 1e-300 to 1e300) both stay within a few roundings of the
  exact values, where the plain formula gives Inf, NaN or zero;
- the zero vector gives the zero vector and length 0, and a vector longer
  than the largest float32 a finite unit vector and an infinite length.
"""

from __future__ import annotations

import math

import numpy as np

from probe import run_probe

ULP = 2.0**-24  # float32's unit roundoff (half an ulp of 1)


def _probe(renderer, v, probe):
    pts = np.zeros((len(v), 4), np.float32)
    pts[:, :3] = v
    return run_probe(renderer, "guard_probe.comp", pts, len(pts), {"PROBE": probe, "PRECISION": 32})


def _vectors(rng, n, lo, hi):
    """n vectors whose components have random signs and magnitudes log-uniform in [10^lo, 10^hi]."""
    mag = 10.0 ** rng.uniform(lo, hi, size=(n, 3))
    return (mag * rng.choice([-1.0, 1.0], size=(n, 3))).astype(np.float32)


def test_same_bits_as_the_plain_formula_in_range(renderer):
    rng = np.random.default_rng(7)
    v = np.concatenate([
        _vectors(rng, 3000, -14, 14),                        # every mix of scales
        _vectors(rng, 1000, -1, 1),                          # around 1
        _vectors(rng, 1000, -25, -5) * np.float32(1e5),      # a tiny component next to a larger one
        _vectors(rng, 500, -1, 1) * np.array([1, 1, 0], np.float32),   # a zero component
        _vectors(rng, 500, -1, 1) * np.array([0, 1, 0], np.float32),   # one non-zero component
    ])
    # components whose squares are subnormal or zero in the plain formula while |v|^2 is not
    v[:200, 2] = np.float32(1e-25)
    d2 = np.sum(v.astype(np.float64) ** 2, axis=1)
    keep = (d2 > 1e-30 * 4) & (d2 < 1e30 / 4)  # clear of the plain formula's own range limits
    v = v[keep]
    assert len(v) > 5000
    got = _probe(renderer, v, 4)
    want = _probe(renderer, v, 5)
    assert np.isfinite(want).all()
    # bit for bit: the same float32 words
    same = got.view(np.uint32) == want.view(np.uint32)
    bad = np.flatnonzero(~same.all(axis=1))
    assert bad.size == 0, (v[bad[:3]], got[bad[:3]], want[bad[:3]])
    # the sample holds unit vectors with a subnormal component (|v_i| < 2^-126 |v|)
    assert (np.abs(want[:, :3]) < np.float32(2.0**-126)).any()


def test_out_of_range_within_roundings_of_float64(renderer):
    rng = np.random.default_rng(11)
    v = np.concatenate([
        _vectors(rng, 1000, 19, 37.5),      # |v|^2 overflows float32
        _vectors(rng, 1000, -37, -16),      # |v|^2 underflows
        _vectors(rng, 1000, -37, 37.5),     # both ends at once
        np.array([[3e38, 0, 0], [0, -1e-37, 0], [1e-37, 1e-37, -1e-37], [3e38, -3e38, 1e38]], np.float32),
    ])
    v64 = v.astype(np.float64)
    length = np.sqrt(np.sum(v64**2, axis=1))
    finite_len = length < np.finfo(np.float32).max
    got = _probe(renderer, v, 4).astype(np.float64)
    u_want = v64 / length[:, None]
    # a few roundings: v / m, a dot product, square roots, divisions (8 units of roundoff)
    assert np.isfinite(got[:, :3]).all()
    assert np.abs(got[:, :3] - u_want).max() <= 8 * ULP
    rel = np.abs(got[finite_len, 3] - length[finite_len]) / length[finite_len]
    assert rel.max() <= 8 * ULP
    assert np.isinf(got[~finite_len, 3]).all() and (~finite_len).sum() >= 1
    # what the guard is for: the plain formula fails on these
    plain = _probe(renderer, v, 5)
    assert not np.isfinite(plain[:, :3]).all() or (plain[:, :3] == 0).all(axis=1).any()


def test_zero_vector(renderer):
    got = _probe(renderer, np.zeros((8, 3), np.float32), 4)
    assert (got == 0).all() and not np.signbit(got[:, 3]).any()


# -- float64 ------------------------------------------------------------------------------------

ULP64 = 2.0**-53


def _fields(e: np.ndarray) -> np.ndarray:
    """(n, 3) signed exponent fields (v_k = a_k 2^(2 e_k)) packed as tests/shaders/guard_probe.comp reads them."""
    u = (e.astype(np.int64) & 0x3FF).astype(np.uint32)
    return (u[:, 0] | (u[:, 1] << 10) | (u[:, 2] << 20)).view(np.float32)


def _probe64(renderer, a, e, probe):
    pts = np.zeros((len(a), 4), np.float32)
    pts[:, :3] = a
    pts[:, 3] = _fields(e)
    words = run_probe(renderer, "guard_probe.comp", pts, 2 * len(pts), {"PROBE": probe, "PRECISION": 64})
    return words.view(np.uint32).reshape(len(a), 8).copy().view(np.float64)  # (u_x, u_y, u_z, |v|)


def _vectors64(rng, n, emax):
    """n float64 vectors: float32 components of magnitudes 10^-6..10^6 and random signs, each times 4^e_k,
    e_k uniform in [-emax, emax]; the float64 values and the (a, e) that make them."""
    a = _vectors(rng, n, -6, 6)
    e = rng.integers(-emax, emax + 1, size=(n, 3))
    with np.errstate(over="ignore", under="ignore"):  # the out-of-range test drops what leaves float64
        return np.ldexp(a.astype(np.float64), 2 * e), a, e


def _hypot(v):
    return np.array([math.hypot(*row) for row in v])


def test_float64_same_bits_as_the_plain_formula_in_range(renderer):
    rng = np.random.default_rng(13)
    v, a, e = _vectors64(rng, 6000, 240)
    # a tiny component next to a larger one: unit-vector components below 2^-1022 (subnormal)
    a[:300] = np.abs(a[:300]) + np.float32(1)
    e[:300] = [200, -330, 0]
    v = np.ldexp(a.astype(np.float64), 2 * e)
    length = _hypot(v)
    keep = (length > 1e-139) & (length < 1e139)  # |v|^2 clear of (1e-280, 1e280), the plain formula's range
    a, e = a[keep], e[keep]
    assert keep.sum() > 3000
    got = _probe64(renderer, a, e, 6)
    want = _probe64(renderer, a, e, 7)
    assert np.isfinite(want).all()
    same = got.view(np.uint64) == want.view(np.uint64)
    bad = np.flatnonzero(~same.all(axis=1))
    assert bad.size == 0, (a[bad[:3]], e[bad[:3]], got[bad[:3]], want[bad[:3]])
    assert (np.abs(want[:, :3]) < 2.0**-1022).any() and (want[:, :3] != 0).all(axis=1).any()


def test_float64_out_of_range_within_roundings(renderer):
    rng = np.random.default_rng(17)
    v, a, e = _vectors64(rng, 4000, 505)
    length = _hypot(v)
    finite = np.isfinite(v).all(axis=1) & (np.abs(v) >= 2.0**-1000).all(axis=1)  # no float64 subnormal input
    out = finite & ((length < 1e-141) | (length > 1e141))
    a, e, v, length = a[out], e[out], v[out], length[out]
    assert len(a) > 1000
    got = _probe64(renderer, a, e, 6)
    assert np.isfinite(got[:, :3]).all()
    fin = np.isfinite(length)
    assert np.abs(got[fin, :3] - v[fin] / length[fin, None]).max() <= 8 * ULP64
    rel = np.abs(got[fin, 3] - length[fin]) / length[fin]
    assert rel.max() <= 8 * ULP64
    assert np.isinf(got[~fin, 3]).all()
    plain = _probe64(renderer, a, e, 7)
    assert not np.isfinite(plain[:, :3]).all() or (plain[:, :3] == 0).all(axis=1).any()
