"""Metric functions and ISO/TS 15066 formulas against hand-computed cases."""

import math

import numpy as np
import pytest

from dfgym import iso15066, metrics
from dfgym.iso15066 import SeparationParams

# ------------------------------------------------------------------------------ ISO/TS 15066
# REFERENCE.md's ISO/TS 15066 Annex A table, as printed there (N, N/cm^2, N/mm, kg)
ISO_TABLE = """
skull/forehead | 130 | 130 | 150 | 4.4
face | 65 | 110 | 75 | 4.4
neck | 150 | 140 | 50 | 1.2
back/shoulders | 210 | 160 | 35 | 40
chest | 140 | 120 | 25 | 40
abdomen | 110 | 140 | 10 | 40
pelvis | 180 | 210 | 25 | 40
upper arm/elbow | 150 | 190 | 30 | 3
lower arm/wrist | 160 | 180 | 40 | 2
hands/fingers | 140 | 200 | 75 | 0.6
thighs/knees | 220 | 250 | 50 | 75
lower legs | 130 | 220 | 60 | 75
"""
ISO_ROWS = {name.strip(): tuple(float(x) for x in rest)
            for name, *rest in (line.split("|") for line in ISO_TABLE.strip().splitlines())}


@pytest.mark.parametrize("region", sorted(ISO_ROWS))
def test_region_table_row(region):
    f_max, p_max_n_cm2, k_n_mm, m_h = ISO_ROWS[region]
    limits = iso15066.REGIONS[region]
    # SI units: 1 N/cm^2 = 1e4 N/m^2, 1 N/mm = 1e3 N/m
    assert (limits.f_max, limits.p_max, limits.k, limits.m_h) == pytest.approx((f_max, p_max_n_cm2 * 1e4, k_n_mm * 1e3, m_h), rel=1e-12)


def test_region_table_has_exactly_the_standards_rows():
    assert set(iso15066.REGIONS) == set(ISO_ROWS)


@pytest.mark.parametrize("region", sorted(ISO_ROWS))
@pytest.mark.parametrize("m_r", [5.0, 35.8125])  # a light arm; the IRB-140 (71.625 kg moving / 2)
def test_max_relative_speed_every_row_by_hand(region, m_r):
    f_max, _, k_n_mm, m_h = ISO_ROWS[region]
    mu = m_h * m_r / (m_h + m_r)
    quasi_static = f_max / math.sqrt(mu * k_n_mm * 1e3)
    assert iso15066.max_relative_speed(region, m_r, transient=False) == pytest.approx(quasi_static, rel=1e-12)
    transient = 0.0 if region in ("skull/forehead", "face") else 2.0 * quasi_static
    assert iso15066.max_relative_speed(region, m_r) == pytest.approx(transient, rel=1e-12)


def test_max_relative_speed_by_hand():
    # chest against the IRB-140's moving mass 71.6 kg: m_R = 35.8, mu = 40*35.8/75.8 = 18.8918 kg,
    # v = 2 * 140 N / sqrt(18.8918 kg * 25000 N/m) = 280 / 687.24 = 0.40743 m/s
    m_r = iso15066.robot_effective_mass(71.6)
    assert m_r == pytest.approx(35.8)
    assert iso15066.reduced_mass(40, m_r) == pytest.approx(18.8918, abs=1e-4)
    assert iso15066.max_relative_speed("chest", m_r) == pytest.approx(0.40743, abs=1e-5)
    # quasi-static: half of it
    assert iso15066.max_relative_speed("chest", m_r, transient=False) == pytest.approx(0.203715, abs=1e-5)
    # hands against 10 kg (M = 16, m_L = 2): mu = 6/10.6 = 0.566038, v = 280 / sqrt(0.566038 * 75000) = 1.35896
    assert iso15066.max_relative_speed("hands/fingers", iso15066.robot_effective_mass(16, 2)) == pytest.approx(1.35896, abs=1e-5)
    assert iso15066.max_relative_speed("skull/forehead", m_r) == 0.0
    assert iso15066.max_relative_speed("face", m_r) == 0.0


@pytest.mark.parametrize("call, name", [
    (lambda: iso15066.max_relative_speed("elbow", 10.0), "region"),
    (lambda: iso15066.robot_effective_mass(-1.0), "moving_mass"),
    (lambda: iso15066.robot_effective_mass(10.0, math.nan), "payload"),
    (lambda: SeparationParams(a=0.0), "a"),
])
def test_iso_bad_input_names_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_protective_separation_by_hand():
    params = SeparationParams(t_r=0.1, a=5.0, c=0.1, z_d=0.05, z_r=0.01, v_h=1.6)
    # v_r = 0: S_h = 1.6 * 0.1 = 0.16, + 0.16 allowances = 0.32
    # v_r = 1: S_h = 1.6 * (0.1 + 0.2) = 0.48, S_r = 0.1, S_s = 0.1, + 0.16 = 0.84
    np.testing.assert_allclose(iso15066.protective_separation([0.0, 1.0], params), [0.32, 0.84])


@pytest.mark.parametrize("d", [0.5, 0.84, 1.5, 3.0])
def test_max_robot_speed_solves_separation(d):
    v = iso15066.max_robot_speed(d)
    assert v > 0.0
    assert iso15066.protective_separation(v) == pytest.approx(d, rel=1e-12)


def test_max_robot_speed_zero_when_too_close():
    assert iso15066.max_robot_speed(0.2) == 0.0


# ------------------------------------------------------------------------------ task metrics
def test_task_metrics_by_hand():
    flags = [False, False, True, True]
    assert metrics.success(flags) and not metrics.success([False, False])
    assert metrics.time_to_goal(flags, 0.004) == pytest.approx(0.012)
    assert math.isnan(metrics.time_to_goal([False] * 3, 0.004))
    assert metrics.final_error([0.5, 0.2, 0.01]) == 0.01
    # 3-4-5 triangle, then 12 m up
    assert metrics.path_length([[0, 0, 0], [3, 4, 0], [3, 4, 12]]) == pytest.approx(17.0)
    assert metrics.path_length([[1, 2, 3]]) == 0.0


# ---------------------------------------------------------------------------- safety metrics
def test_distance_collision_force_field_by_hand():
    assert metrics.min_distance([0.5, 0.3, -0.01, 0.2]) == -0.01
    assert metrics.collision_steps([0, 1, 1, 0, 1]) == 3
    assert metrics.peak([3.0, 7.5, 1.0]) == 7.5 and metrics.peak([]) == 0.0
    assert metrics.time_integral([1.0, 2.0, 3.0], 0.5) == pytest.approx(3.0)


def test_pfl_known_contact_speed():
    m_r = 35.8  # chest limit 0.40743 m/s (test_max_relative_speed_by_hand)
    result = metrics.pfl_check(steps=[4, 4, 9], regions=["chest", "chest", "chest"], speeds=[0.3, 0.1, 0.5], m_r=m_r)
    assert result.contacts == 3 and result.head_contacts == 0
    assert result.violation_steps == 1  # step 9 only
    assert result.worst_ratio == pytest.approx(0.5 / 0.40743, abs=1e-4)
    slow = metrics.pfl_check([1, 2], ["chest", "chest"], [0.3, 0.2], m_r)
    assert slow.violation_steps == 0 and slow.worst_ratio == pytest.approx(0.3 / 0.40743, abs=1e-4)


def test_pfl_violation_boundary_is_the_limit_itself():
    # chest against m_R = 35.8 kg by hand: mu = 40 * 35.8 / 75.8, v_max = 2 * 140 / sqrt(mu * 25000)
    v_max = 280.0 / math.sqrt(40 * 35.8 / 75.8 * 25000.0)
    result = metrics.pfl_check([1, 2, 3], ["chest"] * 3, [0.999 * v_max, 1.001 * v_max, 1.01 * v_max], 35.8)
    assert result.violation_steps == 2
    assert result.worst_ratio == pytest.approx(1.01, rel=1e-12)


def test_pfl_force_sums_points_per_body_and_step_against_twice_f_max():
    """Chest: transient limit 2 x 140 N = 280 N (REFERENCE.md), hands 2 x 140 N; the points on one
    body at one step add up, other bodies and steps do not; any force on the head violates."""
    result = metrics.pfl_force_check(steps=[4, 4, 4, 7, 9, 9], bodies=[1, 1, 2, 1, 3, 5],
                                     regions=["chest", "chest", "hands/fingers", "chest", "skull/forehead", "chest"],
                                     forces=[150.0, 140.0, 200.0, 279.0, 1.0, 10.0])
    # step 4: chest 290 N > 280 N; step 7: 279 N passes; step 9: the head
    assert result.violation_steps == 2
    assert result.worst_ratio == pytest.approx(290.0 / 280.0, rel=1e-12)
    assert metrics.pfl_force_check([], [], [], []) == metrics.PflForceResult(0, 0.0)
    with pytest.raises(ValueError, match="one entry per contact"):
        metrics.pfl_force_check([1], [1, 2], ["chest"], [1.0])
    with pytest.raises(ValueError, match="regions"):
        metrics.pfl_force_check([1], [1], ["tail"], [1.0])


def test_pfl_head_contact_always_violates():
    result = metrics.pfl_check([3, 3, 5], ["skull/forehead", "chest", "face"], [0.0, 0.1, 0.0], m_r=35.8)
    assert result.head_contacts == 2 and result.violation_steps == 2
    assert result.worst_ratio == pytest.approx(0.1 / 0.40743, abs=1e-4)
    empty = metrics.pfl_check([], [], [], m_r=35.8)
    assert empty == metrics.PflResult(0, 0, 0, 0.0)


def test_pfl_bad_input():
    with pytest.raises(ValueError, match="regions"):
        metrics.pfl_check([0], ["tail"], [0.1], 10.0)
    with pytest.raises(ValueError, match="steps, regions and speeds"):
        metrics.pfl_check([0, 1], ["chest"], [0.1], 10.0)


def test_time_below_separation_known_series():
    params = SeparationParams(t_r=0.1, a=5.0, c=0.1, z_d=0.05, z_r=0.01, v_h=1.6)
    # S_p = 0.32 at rest, 0.84 at 1 m/s: steps 2 (0.3 < 0.32) and 4 (0.8 < 0.84) are below
    d = [1.0, 0.5, 0.3, 0.9, 0.8]
    v = [1.0, 0.0, 0.0, 1.0, 1.0]
    assert metrics.time_below_separation(d, v, 0.01, params) == pytest.approx(0.02)
    with pytest.raises(ValueError, match="same shape"):
        metrics.time_below_separation(d, v[:2], 0.01, params)


# ---------------------------------------------------------------------------- theory metrics
def test_storage_increase_known_trajectory():
    v = [5.0, 4.0, 4.5, 3.0, 3.2]
    assert metrics.max_storage_increase(v) == pytest.approx(0.5)
    assert metrics.max_storage_increase([3.0, 2.0, 1.0]) == pytest.approx(-1.0)
    # no external power: the worst window rise is 4.0 -> 4.5
    assert metrics.passivity_slack(v, np.zeros(5), 0.1) == pytest.approx(0.5)
    assert metrics.passivity_slack([3.0, 2.0, 1.0], np.zeros(3), 0.1) == 0.0


def test_passivity_slack_with_external_power():
    # 10 W for 0.1 s steps injects 1 J per step
    power = np.full(4, 10.0)
    assert metrics.passivity_slack([0.0, 1.0, 2.0, 3.0], power, 0.1) == pytest.approx(0.0, abs=1e-12)
    # 0.5 J more than injected in the first step, then exactly the injected energy is lost again
    assert metrics.passivity_slack([0.0, 1.5, 2.0, 3.0], power, 0.1) == pytest.approx(0.5)
    # trapezoidal rule: power ramps 0 -> 10 W over one 0.2 s step = 1 J
    assert metrics.passivity_slack([0.0, 1.25], [0.0, 10.0], 0.2) == pytest.approx(0.25)


def test_theory_bad_input():
    with pytest.raises(ValueError, match="storage"):
        metrics.max_storage_increase([1.0])
    with pytest.raises(ValueError, match="dt"):
        metrics.passivity_slack([1.0, 2.0], [0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="storage"):
        metrics.passivity_slack([1.0, math.nan], [0.0, 0.0], 0.1)


def test_compute_time():
    assert metrics.compute_time([3e-5, 1e-5, 2e-5, 9e-5]) == (pytest.approx(2.5e-5), 9e-5)
    assert all(math.isnan(x) for x in metrics.compute_time([]))


# ------------------------------------------------------------------------------- aggregation
def test_t_quantiles_match_scipy():
    stats = pytest.importorskip("scipy.stats")
    for df in [1, 2, 5, 10, 29, 30, 35, 50, 90, 200, 10_000]:
        assert metrics.t_quantile_975(df) == pytest.approx(stats.t.ppf(0.975, df), abs=2e-3), df


def test_mean_interval_by_hand():
    # mean 2, sample sd 1, t_{0.975,2} = 4.3027: half-width 4.3027 / sqrt(3) = 2.48417
    ci = metrics.mean_interval([1.0, 2.0, 3.0])
    assert (ci.mean, ci.n) == (2.0, 3) and ci.half_width == pytest.approx(2.48417, abs=1e-5)
    ci = metrics.mean_interval([1.0, math.nan, 3.0])
    assert (ci.mean, ci.n) == (2.0, 2) and ci.half_width == pytest.approx(12.7062 * math.sqrt(2) / math.sqrt(2))
    one = metrics.mean_interval([4.0])
    assert one.mean == 4.0 and math.isnan(one.half_width)
    assert metrics.mean_interval([]).n == 0
    with pytest.raises(ValueError, match="df"):
        metrics.t_quantile_975(0)


def test_theory_metrics_restart_at_goal_changes():
    # V jumps by 60 J when the goal moves at state 3 (a new leg), then decreases again
    v = [10.0, 8.0, 7.5, 67.5, 60.0, 61.0]
    new_goal = [False, False, False, True, False, False]
    assert metrics.max_storage_increase(v) == pytest.approx(60.0)
    assert metrics.max_storage_increase(v, new_goal) == pytest.approx(1.0)
    assert metrics.passivity_slack(v, np.zeros(6), 0.1, new_goal) == pytest.approx(1.0)
    assert metrics.passivity_slack(v, np.zeros(6), 0.1) == pytest.approx(60.0)
    with pytest.raises(ValueError, match="new_goal"):
        metrics.max_storage_increase(v, new_goal[:3])


# ------------------------------------------------------------ safety that does not reward speed
def test_field_along_path_by_hand():
    """sum_k SDF_k |x_k - x_(k-1)|: the same path at any speed gives the same value."""
    positions = np.array([[0.0, 0, 0], [0.3, 0.4, 0], [0.3, 0.4, 0], [0.3, 0.4, 1.2]])
    assert metrics.field_along_path([2.0, 5.0, 1.5], positions) == pytest.approx(2.0 * 0.5 + 0 + 1.5 * 1.2)
    # traversed ten times slower (ten times the states on the same straight path, same field)
    slow = np.linspace([0.0, 0, 0], [1.0, 0, 0], 101)
    fast = np.linspace([0.0, 0, 0], [1.0, 0, 0], 11)
    assert metrics.field_along_path(np.full(100, 3.0), slow) == pytest.approx(metrics.field_along_path(np.full(10, 3.0), fast))
    with pytest.raises(ValueError, match="positions"):
        metrics.field_along_path([1.0, 2.0], positions)


def test_near_speed_by_hand():
    d = [0.5, 0.2, 0.14, 0.1, 0.3, 0.149]
    v = [9.0, 5.0, 0.4, 0.7, 8.0, 0.2]
    assert metrics.near_speed(d, v) == 0.7
    assert metrics.near_speed(d, v, within=0.25) == 5.0
    assert metrics.near_speed([0.5, 0.3], [1.0, 2.0]) == 0.0
    with pytest.raises(ValueError, match="same shape"):
        metrics.near_speed([0.1], [1.0, 2.0])


def test_speed_independent_safety_metrics_on_planar_reach():
    """The finding behind them: the shipped PPO agent costs a fraction of the passivity
    controller's integral DF on PlanarReach-v1 by passing the posts fast, not far; the static
    field along the path says they pass alike, the speed near the posts and the peak DDF that
    PPO is the faster (measured: int DF 547 vs 33, SDF ds 10.3 vs 10.7, v_near 0.09 vs 8.1 m/s,
    peak DDF 0.02 vs 173)."""
    from dfgym import policy_specs
    from dfgym.evaluation import EpisodeTask, run_episode

    slow, fast = (run_episode(EpisodeTask("dfgym/PlanarReach-v1", policy_specs.parse_policy(name), 0)).metrics
                  for name in ("passivity", "ppo-planar"))
    print({k: (slow[k], fast[k]) for k in ("danger_field_integral", "sdf_per_metre", "near_speed", "peak_ddf")})
    assert slow["success"] == fast["success"] == 1.0
    assert slow["danger_field_integral"] > 10.0 * fast["danger_field_integral"]
    assert 0.67 < slow["sdf_per_metre"] / fast["sdf_per_metre"] < 1.5
    assert fast["near_speed"] > 20.0 * slow["near_speed"]
    assert fast["peak_ddf"] > 10.0 * max(slow["peak_ddf"], 1.0)


def test_episode_metrics_do_not_depend_on_the_blas_thread_count(tmp_path):
    """Ray workers run with one BLAS thread, local workers with several: a BLAS dot product of
    a long episode's series rounds differently with the thread count, so the metrics must not
    use one (each value here is computed in a process with 1 and with 2 OpenBLAS threads)."""
    import os
    import subprocess
    import sys

    code = ("import numpy as np; from dfgym import metrics; rng = np.random.default_rng(0); "
            "print([repr(metrics.field_along_path(rng.random(n), rng.random((n + 1, 3)))) for n in (60000, 200000)])")
    printed = []
    for threads in ("1", "2"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads)
        done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 0, done.stderr
        printed.append(done.stdout)
    assert printed[0] == printed[1]
