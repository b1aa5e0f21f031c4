"""Mutation check of the oracle tests (issue 16): apply each one-line mutation to the package,
run the tests meant to catch it, restore the file. Not collected by pytest (no test_ prefix).

    python tests/mutations.py [INDEX ...]

Prints CAUGHT or MISSED per mutation and the failing tests. Restores every file in a finally
block; run it on a clean work tree (git status shows what is left if it is interrupted).
"""
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
R, W, L, M = "tests/test_recorder.py", "tests/test_wrist_sensor.py", "tests/test_limits.py", "tests/test_metrics.py"
RANDOM_WRENCH = "tests/test_wrist_sensor.py::test_wrench_under_random_contacts_is_the_saturated_sum_of_pybullets_forces"
MOVING = "tests/test_envs.py::test_moving_posts_follow_their_bounded_paths"
MUTATIONS = [
    ("recorder: contact speed uses the slower of before/after", "dfgym/recorder.py", "float(max(speeds))", "float(min(speeds))", [R]),
    ("recorder: point velocity w x r sign flipped", "dfgym/recorder.py", "return v + np.cross(omega, point - com)", "return v - np.cross(omega, point - com)", [R]),
    ("contact force (torque and sensor): friction 1 sign flipped in x", "dfgym/sim/arm.py", "return (row[4] * row[5] + row[8] * row[9]", "return (row[4] * row[5] - row[8] * row[9]", [R, W]),
    ("contact force (torque and sensor): normal force x1.05 in x", "dfgym/sim/arm.py", "return (row[4] * row[5] +", "return (1.05 * row[4] * row[5] +", [R, W]),
    ("sensor: both frictions' sign flipped", "dfgym/sim/arm.py", "return (row[4] * row[5] + row[8] * row[9] + row[12] * row[13],\n            row[4] * row[6] + row[8] * row[10] + row[12] * row[14],\n            row[4] * row[7] + row[8] * row[11] + row[12] * row[15])", "return (row[4] * row[5] - row[8] * row[9] - row[12] * row[13],\n            row[4] * row[6] - row[8] * row[10] - row[12] * row[14],\n            row[4] * row[7] - row[8] * row[11] - row[12] * row[15])", [W]),
    ("sensor: wrench not saturated", "dfgym/sim/arm.py", "wrench[i] = min(max(wrench[i], -limit[i]), limit[i])", "pass", [RANDOM_WRENCH]),
    ("sensor: flange moved on to the end of the step (the contacts' points are at its start)", "dfgym/sim/arm.py", "self.sensor_index, physicsClientId=self._cid)[4]", "self.sensor_index, computeForwardKinematics=1, physicsClientId=self._cid)[4]", [RANDOM_WRENCH]),
    ("recorder: contact torque moment arm f x p (sign)", "dfgym/sim/arm.py", "mx, my, mz = py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx", "mx, my, mz = pz * fy - py * fz, px * fz - pz * fx, py * fx - px * fy", [R]),
    ("recorder: contact torque without the link's own joint", "dfgym/sim/arm.py", "for i in range(int(row[0])):", "for i in range(int(row[0]) - 1):", [R]),
    ("recorder: stale link states (the fixed bug)", "dfgym/sim/arm.py", "computeLinkVelocity=1, computeForwardKinematics=1,", "computeLinkVelocity=1, computeForwardKinematics=0,", [R]),
    ("recorder: robot speed without the tool point", "dfgym/recorder.py", "for k in range(ja.shape[0] + 1):", "for k in range(ja.shape[0]):", [R]),
    ("recorder: separation capped at 1 m", "dfgym/recorder.py", 'st["human_distance"].append(self._env.surface_distance)', 'st["human_distance"].append(min(self._env.surface_distance, 1.0))', [R]),
    ("recorder: separation + 1 cm", "dfgym/recorder.py", 'st["human_distance"].append(self._env.surface_distance)', 'st["human_distance"].append(self._env.surface_distance + 0.01)', [R]),
    ("recorder: human body velocity from the current pose only", "dfgym/recorder.py", "centre0, axis0 = human0[c[2]]", "centre0, axis0 = human[c[2]]", [R]),
    ("moving posts: second sinusoid's velocity sign flipped", "dfgym/cells/posts.py", "+ amplitude[1, j, d] * frequency[1, j, 0] * np.cos(angle1))", "- amplitude[1, j, d] * frequency[1, j, 0] * np.cos(angle1))", [MOVING]),
    ("moving posts: start offset sin(phi) dropped", "dfgym/cells/posts.py", "rise0, rise1 = np.sin(angle0) - np.sin(phase[0, j, 0]),", "rise0, rise1 = np.sin(angle0),", [MOVING]),
    ("danger field: a link with one end at rest taken as still", "dfgym/_field_kernel.py", "still = closed and va2 == 0.0 and w2 == 0.0", "still = closed and va2 == 0.0", ["tests/test_danger_field.py"]),
    ("distances: the scene's radius left out", "dfgym/distances.py", "- radii[i] - other_radii[k]", "- radii[i]", ["tests/test_distances.py"]),
    ("distances: segment parameter clamped at the wrong end", "dfgym/distances.py", "s, t = _clamp01((b - c) / a), 1.0", "s, t = _clamp01(-c / a), 1.0", ["tests/test_distances.py"]),
    ("recorder: m_R without the first link", "dfgym/recorder.py", "for j in range(1, robot_model.model.njoints)", "for j in range(2, robot_model.model.njoints)", [R]),
    ("human: placements not forgotten after a restored state", "dfgym/sim/human.py", "self._restores = self._world.restores\n            self._positions[:] = np.nan", "self._restores = self._world.restores\n            pass", ["tests/test_human.py"]),
    ("human: no body counts as moved", "dfgym/sim/human.py", "orientations[n, 1], orientations[n, 2], orientations[n, 3])\n        count", "orientations[n, 1], orientations[n, 2], orientations[n, 3]) and False\n        count", ["tests/test_human.py"]),
    ("recorder: m_R = M instead of M/2", "dfgym/recorder.py", "m_r=robot_effective_mass(moving_mass(self._model), PAYLOAD)", "m_r=robot_effective_mass(2 * moving_mass(self._model), PAYLOAD)", [R]),
    ("recorder: power J^T h without the torque rows", "dfgym/recorder.py", 't_ext = kin.ee_jacobian.T @ obs["wrench"]', 't_ext = kin.ee_jacobian[:3].T @ obs["wrench"][:3]', [W]),
    ("sensor: torque r x F order swapped (sign)", "dfgym/sim/arm.py", "wrench[3] += ry * fz - rz * fy\n        wrench[4] += rz * fx - rx * fz\n        wrench[5] += rx * fy - ry * fx", "wrench[3] += rz * fy - ry * fz\n        wrench[4] += rx * fz - rz * fx\n        wrench[5] += ry * fx - rx * fy", [W]),
    ("sensor: torque about the link COM, not the flange", "dfgym/sim/arm.py", "self.sensor_index, physicsClientId=self._cid)[4]", "self.sensor_index, physicsClientId=self._cid)[0]", [W]),
    ("sensor: force x0.95 (z)", "dfgym/sim/arm.py", "wrench[2] += fz", "wrench[2] += 0.95 * fz", [W]),
    ("sensor: torque offset +0.01 N m (z)", "dfgym/sim/arm.py", "wrench[5] += rx * fy - ry * fx", "wrench[5] += rx * fy - ry * fx + 0.01", [W]),
    ("iso: transient factor 2.1", "dfgym/iso15066.py", "TRANSIENT_FACTOR = 2.0", "TRANSIENT_FACTOR = 2.1", [M, R]),
    ("iso: thighs/knees F_max 210", "dfgym/iso15066.py", '"thighs/knees": _region(220,', '"thighs/knees": _region(210,', [M, R]),
    ("iso: lower legs k 50 N/mm", "dfgym/iso15066.py", '"lower legs": _region(130, 220, 60, 75)', '"lower legs": _region(130, 220, 50, 75)', [M]),
    ("iso: S_r = 2 v T_r", "dfgym/iso15066.py", "s_r = v_r * params.t_r", "s_r = 2.0 * v_r * params.t_r", [R]),
    ("metrics: pfl ratio / 1.1", "dfgym/metrics.py", "ratios = speeds[~head] / v_max[~head]", "ratios = speeds[~head] / (1.1 * v_max[~head])", [R]),
    ("metrics: violation at 1.05 v_max", "dfgym/metrics.py", "violating = head | (speeds > v_max)", "violating = head | (speeds > 1.05 * v_max)", [R, M]),
    ("metrics: SSM counts d <= S_p + 2 cm", "dfgym/metrics.py", "np.count_nonzero(d < protective_separation(v, params))", "np.count_nonzero(d < protective_separation(v, params) + 0.02)", [R]),
    ("metrics: passivity slack trapezoid 0.5 -> 0.6", "dfgym/metrics.py", "work = np.concatenate([[0.0], np.cumsum(0.5 * dt", "work = np.concatenate([[0.0], np.cumsum(0.6 * dt", [W]),
    ("firas: threshold 0.9 SDF_t", "dfgym/policies/firas.py", "excess = max(sdf[j] - sdf_threshold, 0.0)", "excess = max(sdf[j] - 0.9 * sdf_threshold, 0.0)", ["tests/test_policies.py::test_firas_command_is_eq17_by_quadrature"]),
    ("firas: gradient factor 2 -> 1", "dfgym/policies/firas.py", "gradient[i] += 2.0 * gain * excess * grad_sdf[j, i]", "gradient[i] += 1.0 * gain * excess * grad_sdf[j, i]", ["tests/test_policies.py::test_firas_command_is_eq17_by_quadrature"]),
    ("passivity: beta from SDF instead of DDF", "dfgym/policies/passivity.py", "beta *= ddf.sum()", "beta *= sdf.sum()", ["tests/test_policies.py::test_acceleration_command_is_eq20"]),
    ("passivity: alpha factor x1.1", "dfgym/policies/passivity.py", "alpha *= sdf.sum()", "alpha *= 1.1 * sdf.sum()", ["tests/test_policies.py::test_acceleration_command_is_eq20"]),
    ("passivity: damping sign flipped", "dfgym/policies/passivity.py", "dissipation[i] = -damping_row(k_d, qd, i)", "dissipation[i] = damping_row(k_d, qd, i)", ["tests/test_policies.py::test_planar_command_is_eq9"]),
    ("pd, firas: damping sign flipped", "dfgym/policies/base.py", "- gradient[i]) - damping_row(k_d, qd, i)", "- gradient[i]) + damping_row(k_d, qd, i)", ["tests/test_policies.py::test_pd_is_attractive_law_with_damping", "tests/test_policies.py::test_firas_command_is_eq17_by_quadrature"]),
    ("lagrangian: new lambda not sent to the envs", "dfgym/lagrangian.py", '        self.training_env.env_method("set_cost_coef", value)\n        self.logger.record', '        self.logger.record', ["tests/test_training.py::test_ppo_lag_trains_on_reward_minus_the_logged_lambda_times_cost"]),
    ("lagrangian: penalty uses half the coefficient", "dfgym/wrappers.py", 'reward - self.cost_coef * info["cost"]', 'reward - 0.5 * self.cost_coef * info["cost"]', ["tests/test_training.py::test_ppo_lag_trains_on_reward_minus_the_logged_lambda_times_cost"]),
    ("irb140: speed clip at 1.1 qd_max", "dfgym/sim/arm.py", "speed = min(max(qd_ref[i] + qdd_ref[i] * dt, -qd_max[i]), qd_max[i])", "speed = min(max(qd_ref[i] + qdd_ref[i] * dt, -1.1 * qd_max[i]), 1.1 * qd_max[i])", [L]),
    ("irb140: no position clip", "dfgym/sim/arm.py", "position, speed = min(max(position, q_lower[i]), q_upper[i]), 0.0", "position, speed = position, 0.0", [L]),
    ("irb140: speed reference kept at the position limit", "dfgym/sim/arm.py", "position, speed = min(max(position, q_lower[i]), q_upper[i]), 0.0", "position, speed = min(max(position, q_lower[i]), q_upper[i]), speed", [L]),
    ("planar: action clip at +-2", "dfgym/envs/core.py", "action[i] = min(max(action[i], -1.0), 1.0) * scale[i]", "action[i] = min(max(action[i], -2.0), 2.0) * scale[i]", [L]),
]
only = sys.argv[1:]
results = []
for i, (name, path, old, new, tests) in enumerate(MUTATIONS):
    if only and str(i) not in only:
        continue
    f = ROOT / path
    text = f.read_text()
    assert text.count(old) == 1, (name, text.count(old))
    f.write_text(text.replace(old, new))
    try:
        with tempfile.TemporaryDirectory() as cache:  # numba re-checks only a kernel's own file: compile afresh
            done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests],
                                  cwd=ROOT, capture_output=True, text=True, timeout=1800,
                                  env={**os.environ, "NUMBA_CACHE_DIR": cache})
        failed = [line.split(" - ")[0].replace("FAILED ", "") for line in done.stdout.splitlines() if line.startswith("FAILED")]
        caught = done.returncode != 0
    finally:
        f.write_text(text)
    results.append((name, caught, failed))
    print(f"{'CAUGHT' if caught else 'MISSED'} | {name} | {', '.join(failed)}", flush=True)
subprocess.run(["git", "status", "--short"], cwd=ROOT)
