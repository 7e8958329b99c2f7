"""The model state along a measured trace (srbfdp.model.trace) and the shared sampling helpers.

trace_state is checked against hand computations on a grain whose burning area is linear in the
web (S_b = S0 + k R, so V = V0 + S0 R + k R^2 / 2 exactly) at a constant pressure (R = r_b t
exactly, and the throat law integrates in closed form), then its clipping rules one by one.
"""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.errors import InputError
from srbfdp.model.trace import PAST_WEB, PRESSURE_FLOOR, trace_state
from srbfdp.motor import Ablation, BurnRateLaw, Grain, Motor, Nozzle, Propellant
from srbfdp.numerics.sampling import block_length, decimate, uniform_step
from srbfdp.physics.gas import rgt0_of

A_REF, N_EXP, P_REF = 0.01, 0.35, 6.894757e6  # [m/s], [-], [Pa]
S0, K_AREA, V0, WEB = 0.05, 1.0, 1.0e-3, 0.02  # [m2], [m2/m], [m3], [m]
R0, V_ABL, BETA = 0.01, 1.0e-4, 0.2  # [m], [m/s], [-]
RHO_P, CSTAR, GAMMA = 1800.0, 1500.0, 1.2


def make_motor() -> Motor:
    web = np.linspace(0.0, WEB, 5)
    return Motor(
        name="linear",
        propellant=Propellant(density=RHO_P, burn_rate=BurnRateLaw.single(A_REF, N_EXP, P_REF), cstar=CSTAR, gamma=GAMMA),
        grain=Grain(web=web, area=S0 + K_AREA * web, initial_free_volume=V0),
        nozzle=Nozzle(throat_radius=R0, exit_radius=2 * R0, ablation=Ablation(v_ref=V_ABL, p_ref=P_REF, beta=BETA)),
    )


def rate(p):
    """r_b = a_ref (p/p_ref)^n [m/s], by hand."""
    return A_REF * (p / P_REF) ** N_EXP


def throat_radius(p, duration):
    """Closed form of the ablation law at constant p over ``duration`` [s] (Eq. 21 form)."""
    return (R0 ** (1 + BETA) + (1 + BETA) * V_ABL * R0**BETA * (p / P_REF) ** (1 - BETA) * duration) ** (1 / (1 + BETA))


H = 1.0e-3
T = H * np.arange(1000)  # 0 .. 0.999 s
P0 = 5.0e6
I_IGN = 100
T_IGN = T[I_IGN]


def test_constant_pressure_from_ignition_is_exact():
    motor = make_motor()
    st = trace_state(T, np.full(T.size, P0), motor, ignition=T_IGN, origin="ignition")
    after = T >= T_IGN
    R = np.where(after, rate(P0) * (T - T_IGN), 0.0)
    np.testing.assert_allclose(st.web, R, rtol=1e-12, atol=1e-15)
    assert R[-1] < WEB, "the test burn must stay inside the web"
    np.testing.assert_allclose(st.burn_area, S0 + K_AREA * R, rtol=1e-12)
    np.testing.assert_allclose(st.free_volume, V0 + S0 * R + 0.5 * K_AREA * R**2, rtol=1e-12)
    r_t = np.where(after, throat_radius(P0, T - T_IGN), R0)
    np.testing.assert_allclose(st.throat_radius, r_t, rtol=1e-12)
    np.testing.assert_allclose(st.throat_area, np.pi * r_t**2, rtol=1e-12)
    np.testing.assert_allclose(st.burn_rate, rate(P0), rtol=1e-14)
    np.testing.assert_allclose(st.volume_rate, (S0 + K_AREA * R) * rate(P0), rtol=1e-12)
    np.testing.assert_array_equal(st.burning, after)
    assert st.pressure_rate is None and st.effective_throat_area is None


def test_record_origin_counts_half_a_step_into_the_first_burning_sample():
    """origin='record': the pressure is 0 before ignition and the trapezoid from the last sample
    before it counts half the first burning sample's rate."""
    motor = make_motor()
    st = trace_state(T, np.full(T.size, P0), motor, ignition=T_IGN)
    after = T >= T_IGN
    np.testing.assert_allclose(st.web, np.where(after, rate(P0) * (T - T_IGN + 0.5 * H), 0.0), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(st.throat_radius, np.where(after, throat_radius(P0, T - T_IGN + 0.5 * H), R0), rtol=1e-12)
    # from the first sample the two origins agree
    a = trace_state(T, np.full(T.size, P0), motor, ignition=T[0])
    b = trace_state(T, np.full(T.size, P0), motor, ignition=T[0], origin="ignition")
    np.testing.assert_array_equal(a.web, b.web)
    np.testing.assert_array_equal(a.throat_radius, b.throat_radius)


def test_nothing_burns_before_ignition_or_at_negative_pressure():
    motor = make_motor()
    p = np.full(T.size, P0)
    p[300:400] = -2.0e5  # a sensor offset
    for origin in ("record", "ignition"):
        st = trace_state(T, p, motor, ignition=T_IGN, origin=origin)
        assert np.all(st.web[:I_IGN] == 0.0) and np.all(st.throat_radius[:I_IGN] == R0), origin
        # R and r_t hold over the negative readings (rate 0; the trapezoid into them counts half)
        assert np.all(np.diff(st.web[300:400]) == 0.0), origin
        assert np.all(np.diff(st.throat_radius[300:400]) == 0.0), origin
        # the mass balance floors p at 1 Pa instead
        np.testing.assert_allclose(st.burn_rate[300:400], rate(PRESSURE_FLOOR), rtol=1e-14)
    # no sample after ignition: nothing burns
    st = trace_state(T, p, motor, ignition=T[-1] + 1.0, origin="ignition")
    assert np.all(st.web == 0.0) and np.all(st.throat_radius == R0) and not st.burning.any()


def test_web_clip_rules():
    motor = make_motor()
    p = np.full(T.size, P0)
    scale = 4.0  # burns the web through at about 0.56 s
    raw = np.where(T >= T[0], scale * rate(P0) * (T - T[0]), 0.0)
    past = raw >= WEB
    assert past.any() and not past.all()
    hold = trace_state(T, p, motor, ignition=T[0], burn_rate_scale=scale)
    np.testing.assert_allclose(hold.web, np.minimum(raw, WEB), rtol=1e-12)
    # clipped at the web: the design curve keeps its last area, V is full
    np.testing.assert_allclose(hold.burn_area[past], S0 + K_AREA * WEB, rtol=1e-12)
    np.testing.assert_allclose(hold.free_volume[past], V0 + S0 * WEB + 0.5 * K_AREA * WEB**2, rtol=1e-12)
    # just past the table: burnt out
    out = trace_state(T, p, motor, ignition=T[0], burn_rate_scale=scale, web_clip=PAST_WEB)
    beyond = raw > WEB
    assert np.all(out.burn_area[beyond] == 0.0) and np.all(out.burn_area[~beyond] > 0.0)
    assert out.web.max() <= WEB * PAST_WEB
    np.testing.assert_allclose(out.free_volume, hold.free_volume, rtol=1e-15)
    # S_b = 0 where the raw integral reached the web, the web itself clipped at it
    zero = trace_state(T, p, motor, ignition=T[0], burn_rate_scale=scale, zero_after_burnout=True)
    assert np.all(zero.burn_area[past] == 0.0)
    np.testing.assert_array_equal(zero.burn_area[~past], hold.burn_area[~past])
    np.testing.assert_array_equal(zero.web, hold.web)
    # not clipped: the raw integral (the web calibration's)
    free = trace_state(T, p, motor, ignition=T[0], burn_rate_scale=scale, web_clip=None)
    np.testing.assert_allclose(free.web, raw, rtol=1e-12)
    assert free.web[-1] > WEB


def test_burn_rate_scale():
    motor = make_motor()
    law = motor.propellant.burn_rate
    assert law.scaled(1.0) is law
    assert law.scaled(1.2).tabs[0].a_ref == pytest.approx(1.2 * A_REF, rel=1e-15)
    p = np.full(T.size, P0)
    one = trace_state(T, p, motor, ignition=T_IGN, origin="ignition")
    two = trace_state(T, p, motor, ignition=T_IGN, origin="ignition", burn_rate_scale=1.2)
    np.testing.assert_allclose(two.web, 1.2 * one.web, rtol=1e-12)
    np.testing.assert_allclose(two.burn_rate, 1.2 * one.burn_rate, rtol=1e-14)
    np.testing.assert_array_equal(two.throat_radius, one.throat_radius)  # the throat does not burn
    assert two.burn_rate_law.tabs[0].a_ref == pytest.approx(1.2 * A_REF)


def test_mass_balance_forms():
    """Algorithm C step 4 on a linear pressure ramp, whose Savitzky-Golay derivative is exact."""
    motor = make_motor()
    slope = 2.0e6  # [Pa/s]
    p = P0 + slope * T
    rgt0 = rgt0_of(motor.propellant)
    qs = trace_state(T, p, motor, ignition=T[0], method="quasi-steady")
    gen = qs.burn_area * rate(p)
    np.testing.assert_allclose(qs.effective_throat_area, CSTAR * RHO_P * gen / p, rtol=1e-12)
    assert qs.pressure_rate is None
    dyn = trace_state(T, p, motor, ignition=T[0], method="dynamic", dp_window=0.02)
    np.testing.assert_allclose(dyn.pressure_rate, slope, rtol=1e-8)
    rho = p / rgt0
    want = CSTAR * ((RHO_P - rho) * gen - dyn.free_volume / (GAMMA * rgt0) * slope) / p
    np.testing.assert_allclose(dyn.effective_throat_area, want, rtol=1e-8)
    iso = trace_state(T, p, motor, ignition=T[0], method="dynamic", kappa=1.0, dp_window=0.02)
    want1 = CSTAR * ((RHO_P - rho) * gen - iso.free_volume / rgt0 * slope) / p
    np.testing.assert_allclose(iso.effective_throat_area, want1, rtol=1e-8)
    with pytest.raises(ValueError):
        trace_state(T, p, motor, ignition=T[0], method="steady")
    with pytest.raises(ValueError):
        trace_state(T, p, motor, ignition=T[0], origin="somewhere")


def test_uniform_step_uniform_and_jittered():
    t = 0.002 * np.arange(500)
    h, uniform = uniform_step(t)
    assert uniform and h == pytest.approx(0.002, rel=1e-12)
    h, uniform = uniform_step(t, require=True)
    assert uniform and h == pytest.approx(0.002, rel=1e-12)
    rng = np.random.default_rng(3)
    jitter = t + 0.002 * rng.uniform(-0.002, 0.002, t.size)  # steps within +-0.4 % of the step
    h, uniform = uniform_step(jitter)
    assert uniform and h == pytest.approx(0.002, rel=0.005)
    assert not uniform_step(jitter, rtol=1e-3)[1]
    with pytest.raises(InputError):
        uniform_step(jitter, rtol=1e-3, require=True)
    assert uniform_step(jitter, rtol=0.02, require=True)[0] == pytest.approx((jitter[-1] - jitter[0]) / (t.size - 1), rel=1e-15)
    # one gap: the median step stands, the sampling is not uniform
    gap = np.r_[t[:200], t[200:] + 0.05]
    h, uniform = uniform_step(gap)
    assert h == pytest.approx(0.002, rel=1e-12) and not uniform
    with pytest.raises(InputError):
        uniform_step(gap, require=True)
    with pytest.raises(InputError):
        uniform_step(t[:2], require=True)


def test_decimate_and_block_length():
    t = 0.001 * np.arange(10)
    x = np.arange(10.0)
    tb, xb = decimate(t, x, 3)  # the trailing partial block is dropped
    np.testing.assert_allclose(xb, [1.0, 4.0, 7.0])
    np.testing.assert_allclose(tb, [0.001, 0.004, 0.007])
    with pytest.raises(InputError):
        decimate(t, x, 4)  # two blocks
    assert decimate(t, x, 4, min_blocks=2)[1].size == 2
    with pytest.raises(InputError):
        decimate(t, x, 1.5)
    assert block_length(0.001, 0.0105) == 10
    assert block_length(0.001, 0.0106, rounding="nearest") == 11
    assert block_length(0.001, 0.0001) == 1
