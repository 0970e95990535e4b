"""Guidance building blocks: switching, LOS geometry, observers, reference model, zigzag rule."""
import math

import numpy as np
import pytest

from oddit.sim import guidance as g
from oddit.errors import ConfigError
from oddit.sim.pilots import get_pilot

WPS = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 20.0]])


def test_path_2d_cross_track_and_along_track_switch():
    pi_h, y_e, k = g.path_2d(50.0, 3.0, WPS, 3, 0, 5.0)
    assert pi_h == 0.0 and y_e == pytest.approx(3.0) and k == 0
    _, _, k = g.path_2d(96.0, 30.0, WPS, 3, 0, 5.0)     # within 5 m along track of the leg's end
    assert k == 1
    pi_h, _, k = g.path_2d(100.0, 50.0, WPS, 3, 1, 5.0)
    assert pi_h == pytest.approx(math.pi / 2) and k == 1  # last leg: no switch past the end
    _, _, k = g.path_2d(100.0, 99.0, WPS, 3, 1, 5.0)
    assert k == 2


def test_path_3d_switches_inside_sphere_only():
    *_, k = g.path_3d(97.0, 0.0, 0.0, WPS, 3, 0, 5.0)
    assert k == 1
    *_, k = g.path_3d(100.0, 0.0, 10.0, WPS, 3, 0, 5.0)   # right above/below but outside the sphere
    assert k == 0
    pi_h, pi_v, y_e, z_e, _ = g.path_3d(100.0, 50.0, 15.0, WPS, 3, 1, 5.0)
    assert pi_v == pytest.approx(-math.atan2(20.0, 100.0))  # diving leg: negative path pitch
    assert z_e > 0                                          # below the path


def test_alos_reduces_to_los_without_adaptation():
    psi, beta = g.alos_heading(0.3, 10.0, 0.0, 20.0, 0.0, 0.05)
    assert psi == pytest.approx(g.los_course(0.3, 10.0, 20.0)) and beta == 0.0


def test_los_observer_and_reference_model_converge():
    angle, rate = 0.0, 0.0
    xd, vd, ad = 0.0, 0.0, 0.0
    for _ in range(4000):
        angle, rate = g.los_observer(angle, rate, 1.0, 0.05, 0.5)
        xd, vd, ad = g.ref_model(xd, vd, ad, 1.0, math.radians(5), 1.0, 0.5, 0.05, True)
    assert angle == pytest.approx(1.0, abs=1e-4) and abs(rate) < 1e-4
    assert xd == pytest.approx(1.0, abs=1e-3)


def test_zigzag_rule():
    d, s = math.radians(20), math.radians(20)
    assert g.zigzag_command(5.0, 0.0, 0.0, 0.0, d, s, 10.0) == 0.0
    assert g.zigzag_command(10.0, 0.0, 0.0, 0.0, d, s, 10.0) == d
    assert g.zigzag_command(40.0, math.radians(21), 0.01, d, d, s, 10.0) == -d
    assert g.zigzag_command(40.0, math.radians(21), -0.01, -d, d, s, 10.0) == -d   # no switch while r < 0
    assert g.zigzag_command(60.0, math.radians(-21), -0.01, -d, d, s, 10.0) == d


def test_unsupported_pair_names_valid_manoeuvres():
    with pytest.raises(ConfigError, match="expected one of waypoint"):
        get_pilot("otter", "zigzag")


def test_course_ekf_tracks_a_straight_run():
    h, U, chi = 0.05, 7.0, 0.6
    xh = np.array([0.0, 0.0, 5.0, 0.0, 0.0])
    P = np.eye(5)
    x_hat = np.zeros(5)
    for k in range(20 * 600):
        t = k * h
        g.course_ekf(xh, P, U * t * math.cos(chi), U * t * math.sin(chi), k % 2 == 0, h, 10.0, 1000.0, 1e-5, 1e-5,
                     x_hat)
    assert xh[2] == pytest.approx(U, rel=0.02) and xh[3] == pytest.approx(chi, abs=0.01) and abs(xh[4]) < 1e-3
    # the corrected estimate of the last step, propagated one step, is the prediction (MSS's x_prd)
    assert x_hat[0] + h * x_hat[2] * math.cos(x_hat[3]) == pytest.approx(xh[0], abs=1e-9)
