"""The paper's reference trajectories and CSV references."""

import numpy as np
import pytest

from smabundle.errors import ConfigError, ParameterError
from smabundle.sim.references import parse_reference


def test_step():
    r = parse_reference("step:1")
    y = r.sample_m(10.0, 0.005)
    assert len(y) == 2000 and np.all(y == 1e-3) and r.default_duration_s == 10.0


def test_staircase_levels():
    r = parse_reference("staircase")
    y = r.sample_m(80.0, 0.005) * 1e3
    assert [y[i * 3200 + 10] for i in range(5)] == [0.0, 2.0, 4.0, 2.0, 0.0]
    assert y[3199] == 0.0 and y[3200] == 2.0  # 16 s plateaus


def test_square_spans():
    r = parse_reference("square")
    assert r.default_duration_s == 80.0
    plateaus = r.plateaus(80.0)
    lows = [e - s for s, e, v in plateaus[:-1] if v == 1.0]
    highs = [e - s for s, e, v in plateaus[:-1] if v == 3.0]
    assert highs[0] == pytest.approx(5.0) and lows[0] == pytest.approx(7.5)  # 0.08 Hz, 1.5x
    assert lows[0] / highs[0] == pytest.approx(1.5)
    assert highs[0] + lows[0] == pytest.approx(1 / 0.08)
    # contraction first: the 80 s are 6 whole periods and one whole 5 s contraction plateau
    assert plateaus[0][:3] == pytest.approx((0.0, 5.0, 3.0))
    assert len(plateaus) == 13 and plateaus[-1] == pytest.approx((75.0, 80.0, 3.0))


def test_csv(tmp_path):
    f = tmp_path / "ref.csv"
    f.write_text("time_s,position_mm\n0,0\n1,2\n2.5,1\n")
    r = parse_reference(f"csv:{f}")
    y = r.sample_m(3.0, 0.5) * 1e3
    np.testing.assert_array_equal(y, [0, 0, 2, 2, 2, 1])


@pytest.mark.parametrize(
    "text, match",
    [("0,1\n1\n", "expected 2 columns"), ("0,0\n1,a\n", "not two numbers"), ("0,0\n0,1\n", "greater"),
     ("1,0\n", "first time must be 0"), ("time,pos\n", "no rows")],
)
def test_bad_csv(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match):
        parse_reference(f"csv:{f}")


def test_bad_specs(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        parse_reference(f"csv:{tmp_path / 'missing.csv'}")
    with pytest.raises(ParameterError, match="not known"):
        parse_reference("ramp:1")
    with pytest.raises(ParameterError, match="must be a number"):
        parse_reference("step:x")
